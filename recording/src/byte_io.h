#pragma once

// Little-endian field I/O for MCAP records (internal). The reader is bounds-checked and "sticky":
// the first field that does not fit records an error naming the field and its absolute file
// offset, and every later read returns a zero value, so a record parser reads all its fields and
// checks ok() once.

#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "framegraph/core/str_cat.h"
#include "framegraph/recording/mcap_format.h"

namespace framegraph::recording::internal {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}

  void U8(std::uint8_t v) { out_.push_back(v); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void Bytes(std::span<const std::uint8_t> bytes) { out_.insert(out_.end(), bytes.begin(), bytes.end()); }
  void Bytes(std::string_view bytes) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
    out_.insert(out_.end(), p, p + bytes.size());
  }
  /// uint32 length + bytes. Precondition: size fits in uint32 (callers bound their inputs).
  void String(std::string_view s) {
    U32(static_cast<std::uint32_t>(s.size()));
    Bytes(s);
  }
  void StringMap(const std::map<std::string, std::string>& map) {
    const std::size_t at = BeginLength32();
    for (const auto& [k, v] : map) {
      String(k);
      String(v);
    }
    EndLength32(at);
  }
  void U16U64Map(const std::map<std::uint16_t, std::uint64_t>& map) {
    const std::size_t at = BeginLength32();
    for (const auto& [k, v] : map) {
      U16(k);
      U64(v);
    }
    EndLength32(at);
  }
  /// Reserves a uint32 byte-length field; EndLength32 fills in the bytes written since.
  std::size_t BeginLength32() {
    U32(0);
    return out_.size();
  }
  void EndLength32(std::size_t at) { Patch(at - 4, out_.size() - at, 4); }
  /// Starts a record: opcode and a placeholder content length; EndRecord fills it in.
  std::size_t BeginRecord(std::uint8_t opcode) {
    U8(opcode);
    U64(0);
    return out_.size();
  }
  void EndRecord(std::size_t at) { Patch(at - 8, out_.size() - at, 8); }

  std::size_t size() const { return out_.size(); }

 private:
  void Le(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void Patch(std::size_t at, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::vector<std::uint8_t>& out_;
};

/// Which record a ByteReader reads, for error messages ("Chunk record at offset 123"), formatted
/// only when an error happens: parsing a message must not cost a string.
struct RecordContext {
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;
  std::string Describe() const {
    return core::StrCat(mcap::OpcodeName(opcode), " record at offset ", std::to_string(offset));
  }
};

class ByteReader {
 public:
  /// `bytes` start at absolute file offset `base`; `context` names the record in error messages.
  ByteReader(std::span<const std::uint8_t> bytes, std::uint64_t base, RecordContext context)
      : bytes_(bytes), base_(base), context_(context) {}

  std::uint8_t U8(std::string_view field) { return static_cast<std::uint8_t>(Le(field, 1)); }
  std::uint16_t U16(std::string_view field) { return static_cast<std::uint16_t>(Le(field, 2)); }
  std::uint32_t U32(std::string_view field) { return static_cast<std::uint32_t>(Le(field, 4)); }
  std::uint64_t U64(std::string_view field) { return Le(field, 8); }

  std::span<const std::uint8_t> Bytes(std::uint64_t n, std::string_view field) {
    if (!Need(n, field)) return {};
    const auto out = bytes_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return out;
  }
  std::string String(std::string_view field) {
    const std::uint32_t n = U32(field);
    const auto b = Bytes(n, field);
    return std::string(reinterpret_cast<const char*>(b.data()), b.size());
  }
  /// A uint32-length-prefixed region as its own reader (for maps and arrays).
  ByteReader Sub32(std::string_view field) {
    const std::uint64_t at = offset();
    const std::uint32_t n = U32(field);
    const auto b = Bytes(n, field);
    ByteReader sub(b, at + 4, context_);
    if (!ok()) sub.Fail(error_);
    return sub;
  }
  std::map<std::string, std::string> StringMap(std::string_view field) {
    std::map<std::string, std::string> out;
    ByteReader sub = Sub32(field);
    while (sub.ok() && sub.remaining() > 0) {
      std::string k = sub.String(field);
      std::string v = sub.String(field);
      if (sub.ok()) out[std::move(k)] = std::move(v);
    }
    Adopt(sub);
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> U16U64Map(std::string_view field) {
    std::map<std::uint16_t, std::uint64_t> out;
    ByteReader sub = Sub32(field);
    while (sub.ok() && sub.remaining() > 0) {
      const std::uint16_t k = sub.U16(field);
      const std::uint64_t v = sub.U64(field);
      if (sub.ok()) out[k] = v;
    }
    Adopt(sub);
    return out;
  }
  std::span<const std::uint8_t> Rest() { return Bytes(remaining(), "data"); }

  bool ok() const { return error_.empty(); }
  const RecordContext& context() const { return context_; }
  const std::string& error() const { return error_; }
  std::uint64_t offset() const { return base_ + pos_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  /// Records a failure (the first one wins).
  void Fail(std::string message) {
    if (error_.empty()) error_ = std::move(message);
    pos_ = bytes_.size();
  }

 private:
  bool Need(std::uint64_t n, std::string_view field) {
    if (!ok()) return false;
    if (n > remaining()) {
      Fail(core::StrCat(context_.Describe(), ": field ", field, " at offset ", std::to_string(offset()), " needs ",
                        std::to_string(n), " bytes but only ", std::to_string(remaining()), " are left"));
      return false;
    }
    return true;
  }
  std::uint64_t Le(std::string_view field, int n) {
    if (!Need(static_cast<std::uint64_t>(n), field)) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint64_t{bytes_[pos_ + static_cast<std::size_t>(i)]} << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  void Adopt(const ByteReader& sub) {
    if (!sub.ok()) Fail(sub.error());
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
  RecordContext context_;
  std::string error_;
};

}  // namespace framegraph::recording::internal
