#pragma once

// The one dds_take loop: every reader in framegraph drains its samples through TakeEach (or,
// for the serialized bytes, TakeEachSerialized).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

namespace framegraph::transport {

struct NoBatchHook {
  void operator()() const {}
};

/// Takes every sample available on `reader` in loaned batches of `Batch`, calling
/// `on_sample(const Sample&)` for each one that carries data (disposals and unregistrations carry
/// none). After each batch, once its loan is back with Cyclone, calls `on_batch()`. Returns the
/// number of samples handed to on_sample. If on_sample throws, the loan is still returned and the
/// exception propagates; callbacks that must go on after a bad sample catch inside on_sample.
template <typename Sample, std::uint32_t Batch = 16, typename OnSample, typename OnBatch = NoBatchHook>
std::size_t TakeEach(dds_entity_t reader, OnSample&& on_sample, OnBatch&& on_batch = {}) {
  static_assert(Batch > 0);
  std::size_t handled = 0;
  void* samples[Batch] = {};
  dds_sample_info_t infos[Batch];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, infos, Batch, Batch);
    if (n <= 0) break;
    struct LoanGuard {
      dds_entity_t reader;
      void** samples;
      dds_return_t n;
      ~LoanGuard() { dds_return_loan(reader, samples, n); }
    };
    {
      const LoanGuard guard{reader, samples, n};
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        on_sample(*static_cast<const Sample*>(samples[i]));
        ++handled;
      }
    }
    on_batch();
    if (static_cast<std::uint32_t>(n) < Batch) break;
  }
  return handled;
}

/// As TakeEach, but `on_sample(const Sample&, const dds_sample_info_t&)` also gets the sample's
/// info (e.g. its publication handle), and samples without data (disposals, unregistrations) are
/// passed to `on_invalid(const dds_sample_info_t&)`. Returns the number of valid samples.
template <typename Sample, std::uint32_t Batch = 16, typename OnSample, typename OnInvalid>
std::size_t TakeEachWithInfo(dds_entity_t reader, OnSample&& on_sample, OnInvalid&& on_invalid) {
  static_assert(Batch > 0);
  std::size_t handled = 0;
  void* samples[Batch] = {};
  dds_sample_info_t infos[Batch];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, infos, Batch, Batch);
    if (n <= 0) break;
    struct LoanGuard {
      dds_entity_t reader;
      void** samples;
      dds_return_t n;
      ~LoanGuard() { dds_return_loan(reader, samples, n); }
    };
    {
      const LoanGuard guard{reader, samples, n};
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) {
          on_invalid(infos[i]);
          continue;
        }
        on_sample(*static_cast<const Sample*>(samples[i]), infos[i]);
        ++handled;
      }
    }
    if (static_cast<std::uint32_t>(n) < Batch) break;
  }
  return handled;
}

/// TakeEach for recorders: takes every sample available on `reader` in its serialized form, the
/// bytes as Cyclone received them (the 4-byte encapsulation header included; dds_takecdr), and
/// calls `on_sample(std::span<const std::uint8_t> bytes, const dds_sample_info_t& info)` for each
/// that carries data. The bytes live in `scratch` and are valid only during the call. Returns the
/// number handled. If on_sample throws, every serdata is still released.
template <std::uint32_t Batch = 16, typename OnSample>
std::size_t TakeEachSerialized(dds_entity_t reader, std::vector<std::uint8_t>& scratch, OnSample&& on_sample) {
  static_assert(Batch > 0);
  std::size_t handled = 0;
  ddsi_serdata* samples[Batch] = {};
  dds_sample_info_t infos[Batch];
  for (;;) {
    const dds_return_t n = dds_takecdr(reader, samples, Batch, infos, DDS_ANY_STATE);
    if (n <= 0) break;
    struct Unref {
      ddsi_serdata** samples;
      dds_return_t n;
      ~Unref() {
        for (dds_return_t i = 0; i < n; ++i) ddsi_serdata_unref(samples[i]);
      }
    };
    {
      const Unref guard{samples, n};
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const std::uint32_t size = ddsi_serdata_size(samples[i]);
        scratch.resize(size);
        ddsi_serdata_to_ser(samples[i], 0, size, scratch.data());
        on_sample(std::span<const std::uint8_t>(scratch.data(), size), infos[i]);
        ++handled;
      }
    }
    if (static_cast<std::uint32_t>(n) < Batch) break;
  }
  return handled;
}

}  // namespace framegraph::transport
