#include "raw_sample_type.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata_default.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <dds/ddsi/q_radmin.h>

namespace framegraph::transport {
namespace {

// The encapsulation header: a big-endian 16-bit representation identifier, then 16 bits of
// options whose low two bits count the padding bytes at the end (XTypes 1.3, 7.6.3.1.2).
constexpr std::uint32_t kHeaderBytes = 4;
constexpr unsigned kCdrBe = 0x0000;   // XCDR1, big-endian
constexpr unsigned kCdrLe = 0x0001;   // XCDR1, little-endian
constexpr unsigned kCdr2Be = 0x0006;  // XCDR2 plain (a @final type), big-endian
constexpr unsigned kCdr2Le = 0x0007;  // XCDR2 plain, little-endian
constexpr std::uint32_t kXcdr1 = 1;   // Cyclone's CDR_ENC_VERSION_1
constexpr std::uint32_t kXcdr2 = 2;

struct RawType {
  ddsi_sertype c;  // first: Cyclone hands back &c
  const dds_topic_descriptor_t* desc;
  // What Cyclone's stream functions (dds_stream_normalize, _read_sample, _write_sample) read of a
  // type: the descriptor's ops, size, alignment and flags, in `type`. opt_size_xcdr1/2 stay 0,
  // which turns off their memcpy shortcut (it would need Cyclone's own analysis of the type).
  ddsi_sertype_default layout;
};

// One allocation per sample: this struct, then its bytes (the storage below), as Cyclone's own
// serdata keeps them.
struct RawSample {
  ddsi_serdata c;              // first: Cyclone hands back &c
  std::uint32_t size;          // bytes, the encapsulation header included
  std::uint32_t xcdr_version;  // set by ValidateRawSample
  bool valid;                  // ValidateRawSample returned true
  // The storage follows the struct at an 8-aligned offset, and the bytes start kHeaderBytes into
  // it: the data after the header is then 8-aligned, as Cyclone's stream functions expect.
  unsigned char* storage() { return reinterpret_cast<unsigned char*>(this) + kStorageOffset; }
  const unsigned char* storage() const { return reinterpret_cast<const unsigned char*>(this) + kStorageOffset; }
  unsigned char* bytes() { return storage() + kHeaderBytes; }
  const unsigned char* bytes() const { return storage() + kHeaderBytes; }
  static const std::size_t kStorageOffset;
};
const std::size_t RawSample::kStorageOffset = (sizeof(RawSample) + 7) / 8 * 8;
static_assert(std::is_standard_layout_v<RawType> && std::is_standard_layout_v<RawSample>,
              "Cyclone's pointers to the first members are cast back to these");

const RawType& TypeOf(const ddsi_sertype* t) { return *reinterpret_cast<const RawType*>(t); }
RawSample& SampleOf(ddsi_serdata* d) { return *reinterpret_cast<RawSample*>(d); }
const RawSample& SampleOf(const ddsi_serdata* d) { return *reinterpret_cast<const RawSample*>(d); }

extern const ddsi_serdata_ops kRawSerdataOps;

// ---- serdata ---------------------------------------------------------------------------------
// Allocation failures return nullptr: these run on Cyclone's threads, and Cyclone drops a sample
// whose serdata could not be made.
RawSample* NewSample(const ddsi_sertype* type, ddsi_serdata_kind kind, std::size_t size) {
  if (size > std::numeric_limits<std::uint32_t>::max() - 16) return nullptr;
  // Room for alignup4(size) bytes after the kHeaderBytes offset: to_ser may be asked for the
  // padding up to the next multiple of 4, which must read as zeros.
  const std::size_t storage_bytes = (kHeaderBytes + size + 3 + 7) / 8 * 8;
  void* memory = ::operator new(RawSample::kStorageOffset + storage_bytes, std::nothrow);  // 16-aligned
  if (memory == nullptr) return nullptr;
  auto* d = new (memory) RawSample{};
  std::memset(d->bytes() + size, 0, 3);
  ddsi_serdata_init(&d->c, type, kind);
  d->c.hash = type->serdata_basehash;  // keyless: one instance
  d->size = static_cast<std::uint32_t>(size);
  return d;
}

void FreeSample(ddsi_serdata* dcmn) {
  RawSample* d = &SampleOf(dcmn);
  static_assert(std::is_trivially_destructible_v<RawSample>);
  ::operator delete(static_cast<void*>(d));
}

bool EqualKey(const ddsi_serdata* a, const ddsi_serdata* b) { return a->ops == b->ops; }

std::uint32_t SampleSize(const ddsi_serdata* d) { return SampleOf(d).size; }

ddsi_serdata* FromFragments(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* fragchain,
                            std::size_t size) {
  RawSample* d = NewSample(type, kind, size);
  if (d == nullptr) return nullptr;
  // The fragments come in order of offset and may overlap; each adds the bytes past what is
  // already there. This copy is all the receive thread does with a sample.
  std::uint32_t have = 0;
  for (const nn_rdata* f = fragchain; f != nullptr && have < d->size; f = f->nextfrag) {
    if (f->maxp1 <= have) continue;
    if (f->min > have) break;  // a hole: refused below
    const std::uint32_t end = std::min(f->maxp1, d->size);
    const unsigned char* payload = NN_RMSG_PAYLOADOFF(f->rmsg, NN_RDATA_PAYLOAD_OFF(f));
    std::memcpy(d->bytes() + have, payload + (have - f->min), end - have);
    have = end;
  }
  if (have != d->size) {
    FreeSample(&d->c);
    return nullptr;
  }
  return &d->c;
}

ddsi_serdata* FromIov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                      const ddsrt_iovec_t* iov, std::size_t size) {
  RawSample* d = NewSample(type, kind, size);
  if (d == nullptr) return nullptr;
  std::size_t have = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && have < size; ++i) {
    const std::size_t n = std::min<std::size_t>(iov[i].iov_len, size - have);
    if (n > 0) std::memcpy(d->bytes() + have, iov[i].iov_base, n);
    have += n;
  }
  if (have != size) {
    FreeSample(&d->c);
    return nullptr;
  }
  return &d->c;
}

ddsi_serdata* FromKeyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  // Keyless: a disposal or unregistration names no key, and the sample carries no data.
  RawSample* d = NewSample(type, SDK_KEY, 0);
  return d == nullptr ? nullptr : &d->c;
}

ddsi_serdata* FromSample(const ddsi_sertype* type, ddsi_serdata_kind kind, const void* sample) {
  // Not on the request path (the type has no writers here); for completeness, e.g. a writer of
  // this very type in the same process. Serialized as Cyclone would: XCDR1, little-endian.
  dds_ostream_t os;
  dds_ostream_init(&os, 0, kXcdr1);
  if (kind == SDK_DATA && !dds_stream_write_sample(&os, sample, &TypeOf(type).layout)) {
    dds_ostream_fini(&os);
    return nullptr;
  }
  RawSample* d = NewSample(type, kind, kHeaderBytes + os.m_index);
  if (d != nullptr) {
    const unsigned char header[kHeaderBytes] = {0x00, 0x01, 0x00, 0x00};
    std::memcpy(d->bytes(), header, kHeaderBytes);
    if (os.m_index > 0) std::memcpy(d->bytes() + kHeaderBytes, os.m_buffer, os.m_index);
    d->xcdr_version = kXcdr1;
    d->valid = true;
  }
  dds_ostream_fini(&os);
  return d == nullptr ? nullptr : &d->c;
}

void ToSer(const ddsi_serdata* dcmn, std::size_t off, std::size_t sz, void* buf) {
  if (sz > 0) std::memcpy(buf, SampleOf(dcmn).bytes() + off, sz);
}

ddsi_serdata* ToSerRef(const ddsi_serdata* dcmn, std::size_t off, std::size_t sz, ddsrt_iovec_t* ref) {
  ref->iov_base = const_cast<unsigned char*>(SampleOf(dcmn).bytes() + off);
  ref->iov_len = static_cast<decltype(ref->iov_len)>(sz);
  return ddsi_serdata_ref(dcmn);
}

void ToSerUnref(ddsi_serdata* d, const ddsrt_iovec_t*) { ddsi_serdata_unref(d); }

bool ToSample(const ddsi_serdata* dcmn, void* sample, void** bufptr, void*) {
  const RawSample& d = SampleOf(dcmn);
  if (bufptr != nullptr) return false;     // caller-provided memory: not supported (nor asked for)
  if (d.c.kind != SDK_DATA) return true;   // keyless: a key-only sample has nothing to fill in
  if (!d.valid) return false;              // unchecked bytes are never deserialized
  dds_istream_t is;
  dds_istream_init(&is, d.size - kHeaderBytes, d.bytes() + kHeaderBytes, d.xcdr_version);
  dds_stream_read_sample(&is, sample, &TypeOf(d.c.type).layout);
  dds_istream_fini(&is);
  return true;
}

ddsi_serdata* ToUntyped(const ddsi_serdata* dcmn) {
  // The instance key Cyclone keeps per instance: keyless, so an empty one. Its type pointer is
  // cleared (as Cyclone's own do): an untyped serdata may outlive the sertype.
  RawSample* d = NewSample(dcmn->type, SDK_KEY, 0);
  if (d == nullptr) return nullptr;
  d->c.type = nullptr;
  return &d->c;
}

bool UntypedToSample(const ddsi_sertype*, const ddsi_serdata*, void*, void**, void*) { return true; }

std::size_t Print(const ddsi_sertype*, const ddsi_serdata* dcmn, char* buf, std::size_t size) {
  const int n = std::snprintf(buf, size, "(%u bytes as received)", static_cast<unsigned>(SampleOf(dcmn).size));
  return n < 0 ? 0 : static_cast<std::size_t>(n);
}

void GetKeyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) { std::memset(buf->value, 0, sizeof buf->value); }

const ddsi_serdata_ops kRawSerdataOps = {
    .eqkey = EqualKey,
    .get_size = SampleSize,
    .from_ser = FromFragments,
    .from_ser_iov = FromIov,
    .from_keyhash = FromKeyhash,
    .from_sample = FromSample,
    .to_ser = ToSer,
    .to_ser_ref = ToSerRef,
    .to_ser_unref = ToSerUnref,
    .to_sample = ToSample,
    .to_untyped = ToUntyped,
    .untyped_to_sample = UntypedToSample,
    .free = FreeSample,
    .print = Print,
    .get_keyhash = GetKeyhash,
#ifdef DDS_HAS_SHM
    // Iceoryx delivery is never configured for framegraph (docs/shared-memory.md is its own
    // segment); without these Cyclone does not offer it for this type.
    .get_sample_size = nullptr,
    .from_iox_buffer = nullptr,
#endif
};

// ---- sertype ---------------------------------------------------------------------------------
// The sample operations serve dds_read/dds_take on a reader of this type. The request reader
// only ever takes serialized (dds_takecdr), but they are real: they are the generated type's.
void FreeType(ddsi_sertype* tp) {
  ddsi_sertype_fini(tp);
  delete reinterpret_cast<RawType*>(tp);
}

void ZeroSamples(const ddsi_sertype* tp, void* samples, std::size_t count) {
  std::memset(samples, 0, TypeOf(tp).desc->m_size * count);
}

void ReallocSamples(void** ptrs, const ddsi_sertype* tp, void* old, std::size_t oldcount, std::size_t count) {
  const std::size_t size = TypeOf(tp).desc->m_size;
  auto* buf = static_cast<char*>(old);
  if (count != oldcount) {
    buf = static_cast<char*>(dds_realloc(old, size * count));
    if (count > oldcount) std::memset(buf + size * oldcount, 0, size * (count - oldcount));
  }
  for (std::size_t i = 0; i < count; ++i) ptrs[i] = buf + i * size;
}

void FreeSamples(const ddsi_sertype* tp, void** ptrs, std::size_t count, dds_free_op_t op) {
  if (count == 0) return;
  if ((op & DDS_FREE_CONTENTS_BIT) != 0) {
    for (std::size_t i = 0; i < count; ++i) dds_stream_free_sample(ptrs[i], TypeOf(tp).desc->m_ops);
  }
  if ((op & DDS_FREE_ALL_BIT) != 0) dds_free(ptrs[0]);
}

bool EqualTypes(const ddsi_sertype* a, const ddsi_sertype* b) { return TypeOf(a).desc == TypeOf(b).desc; }

std::uint32_t HashType(const ddsi_sertype* tp) {
  const auto p = reinterpret_cast<std::uintptr_t>(TypeOf(tp).desc);
  return static_cast<std::uint32_t>(p ^ (p >> 32));
}

std::size_t SerializedSize(const ddsi_sertype*, const void*) { return std::numeric_limits<std::size_t>::max(); }
bool SerializeInto(const ddsi_sertype*, const void*, void*, std::size_t) { return false; }

const ddsi_sertype_ops kRawSertypeOps = {
    .version = ddsi_sertype_v0,
    .arg = nullptr,
    .free = FreeType,
    .zero_samples = ZeroSamples,
    .realloc_samples = ReallocSamples,
    .free_samples = FreeSamples,
    .equal = EqualTypes,
    .hash = HashType,
    // No type information of its own: writers of the generated type match it by name.
    .type_id = nullptr,
    .type_map = nullptr,
    .type_info = nullptr,
    .derive_sertype = nullptr,
    // dds_serialize-style helpers: not offered (the type is for reading).
    .get_serialized_size = SerializedSize,
    .serialize_into = SerializeInto,
};

unsigned Be16(const unsigned char* p) { return (static_cast<unsigned>(p[0]) << 8) | p[1]; }

ddsi_sertype* NewType(const dds_topic_descriptor_t& desc) {
  auto* t = new RawType{};
  t->desc = &desc;
  t->layout.write_encoding_version = kXcdr1;
  t->layout.type.size = desc.m_size;
  t->layout.type.align = desc.m_align;
  t->layout.type.flagset = desc.m_flagset;
  t->layout.type.ops.nops = dds_stream_countops(desc.m_ops, desc.m_nkeys, desc.m_keys);
  t->layout.type.ops.ops = const_cast<std::uint32_t*>(desc.m_ops);
  ddsi_sertype_init(&t->c, desc.m_typename, &kRawSertypeOps, &kRawSerdataOps, /*topickind_no_key=*/true);
  return &t->c;
}

}  // namespace

dds_entity_t CreateRawSampleTopic(dds_entity_t participant, const dds_topic_descriptor_t& desc, const char* name) {
  if (desc.m_nkeys != 0) return DDS_RETCODE_BAD_PARAMETER;  // instances would need real keys
  ddsi_sertype* sertype = NewType(desc);
  // Cyclone takes the sertype over (and frees it through FreeType when the topic goes). On
  // failure its ownership is not documented, so it is left alone: a failure here ends start-up.
  return dds_create_topic_sertype(participant, name, &sertype, nullptr, nullptr, nullptr);
}

bool IsRawSample(const ddsi_serdata* sample) { return sample != nullptr && sample->ops == &kRawSerdataOps; }

bool ValidateRawSample(ddsi_serdata* sample) {
  if (!IsRawSample(sample)) return false;
  RawSample& d = SampleOf(sample);
  if (d.valid) return true;
  if (d.c.kind != SDK_DATA || d.size < kHeaderBytes) return false;
  unsigned char* header = d.bytes();
  bool big_endian = false;
  switch (Be16(header)) {
    case kCdrBe: big_endian = true; [[fallthrough]];
    case kCdrLe: d.xcdr_version = kXcdr1; break;
    case kCdr2Be: big_endian = true; [[fallthrough]];
    case kCdr2Le: d.xcdr_version = kXcdr2; break;
    default: return false;  // parameter lists, delimited or XML: not how this @final type travels
  }
  const std::uint32_t padding = header[3] & 0x3u;
  if (d.size - kHeaderBytes < padding) return false;
  const std::uint32_t data_bytes = d.size - kHeaderBytes - padding;
  std::uint32_t used = 0;
  if (!dds_stream_normalize(d.bytes() + kHeaderBytes, data_bytes, big_endian, d.xcdr_version, &TypeOf(d.c.type).layout,
                            /*just_key=*/false, &used)) {
    return false;
  }
  if (big_endian) header[1] = static_cast<unsigned char>(d.xcdr_version == kXcdr1 ? kCdrLe : kCdr2Le);  // now swapped
  d.valid = true;
  return true;
}

RawSampleTypeForTesting::RawSampleTypeForTesting(const dds_topic_descriptor_t& desc) : type_(NewType(desc)) {}

RawSampleTypeForTesting::~RawSampleTypeForTesting() { ddsi_sertype_unref(type_); }

ddsi_serdata* RawSampleTypeForTesting::Sample(const unsigned char* bytes, std::size_t size) const {
  ddsrt_iovec_t iov;
  iov.iov_base = const_cast<unsigned char*>(bytes);
  iov.iov_len = static_cast<decltype(iov.iov_len)>(size);
  return FromIov(type_, SDK_DATA, 1, &iov, size);
}

}  // namespace framegraph::transport
