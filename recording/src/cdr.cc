#include "framegraph/recording/cdr.h"

#include <bit>
#include <cstdio>
#include <cstring>

#include "framegraph/core/str_cat.h"

namespace framegraph::recording {
namespace {

using core::StrCat;

constexpr std::size_t kEncapsulationSize = 4;

/// The body of a CDR payload, read with alignment and byte order (internal). Every read is
/// bounds-checked; the first failure sticks and names its payload offset.
class CdrReader {
 public:
  CdrReader(std::span<const std::uint8_t> body, bool big_endian, std::size_t max_align)
      : body_(body), big_endian_(big_endian), max_align_(max_align) {}

  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Read(field, 4)); }
  std::int32_t I32(const char* field) { return static_cast<std::int32_t>(U32(field)); }
  double F64(const char* field) { return std::bit_cast<double>(Read(field, 8)); }

  /// string: uint32 length including the NUL, the bytes, the NUL.
  std::string String(const char* field) {
    const std::size_t at = Offset();
    const std::uint32_t n = U32(field);
    if (!ok()) return {};
    std::string problem;
    if (n == 0) {
      problem = "has length 0 (CDR strings carry their NUL)";
    } else if (n > Left()) {
      problem = StrCat("claims ", std::to_string(n), " bytes, ", std::to_string(Left()), " are left");
    } else if (body_[pos_ + n - 1] != 0) {
      problem = "does not end in NUL";
    } else if (std::memchr(body_.data() + pos_, 0, n - 1) != nullptr) {
      problem = "holds a NUL before its end";
    }
    if (!problem.empty()) {
      Fail(at, StrCat("string ", field, " ", problem));
      return {};
    }
    std::string out(reinterpret_cast<const char*>(body_.data() + pos_), n - 1);
    pos_ += n;
    return out;
  }

  /// sequence length, bounded by the bytes left (each element needs at least `min_element`
  /// bytes) and by kMaxCdrTransforms.
  std::uint32_t SequenceLength(const char* field, std::size_t min_element) {
    const std::size_t at = Offset();
    const std::uint32_t n = U32(field);
    if (!ok()) return 0;
    if (n > kMaxCdrTransforms) {
      Fail(at, StrCat("sequence ", field, " claims ", std::to_string(n), " elements, more than the ",
                      std::to_string(kMaxCdrTransforms), " allowed"));
      return 0;
    }
    if (std::uint64_t{n} * min_element > Left()) {
      Fail(at, StrCat("sequence ", field, " claims ", std::to_string(n), " elements, but only ",
                      std::to_string(Left()), " bytes are left"));
      return 0;
    }
    return n;
  }

  /// After the last field: at most 3 bytes of alignment padding may follow.
  void End() {
    if (ok() && Left() > 3) {
      Fail(Offset(), StrCat(std::to_string(Left()), " bytes follow the end of the message"));
    }
  }

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

 private:
  /// Payload offset (the encapsulation header counts, so offsets match a hex dump of the payload).
  std::size_t Offset() const { return kEncapsulationSize + pos_; }
  std::size_t Left() const { return body_.size() - pos_; }
  void Fail(std::size_t at, std::string what) {
    if (error_.empty()) error_ = StrCat("cdr: ", what, " at payload offset ", std::to_string(at));
    pos_ = body_.size();
  }
  std::uint64_t Read(const char* field, std::size_t size) {
    if (!ok()) return 0;
    const std::size_t align = size < max_align_ ? size : max_align_;
    const std::size_t padded = (pos_ + align - 1) / align * align;
    if (padded > body_.size() || size > body_.size() - padded) {
      Fail(Offset(), StrCat(field, " needs ", std::to_string(size), " bytes, ",
                            std::to_string(padded > body_.size() ? 0 : body_.size() - padded), " are left"));
      return 0;
    }
    pos_ = padded;
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < size; ++i) {
      const std::uint64_t byte = body_[pos_ + i];
      v |= big_endian_ ? byte << (8 * (size - 1 - i)) : byte << (8 * i);
    }
    pos_ += size;
    return v;
  }

  std::span<const std::uint8_t> body_;
  bool big_endian_;
  std::size_t max_align_;
  std::size_t pos_ = 0;
  std::string error_;
};

class CdrWriter {
 public:
  explicit CdrWriter(CdrEncoding encoding)
      : big_endian_(encoding == CdrEncoding::kCdrBe || encoding == CdrEncoding::kCdr2Be),
        max_align_(encoding == CdrEncoding::kCdrBe || encoding == CdrEncoding::kCdrLe ? 8 : 4) {
    const auto id = static_cast<std::uint16_t>(encoding);
    out_ = {static_cast<std::uint8_t>(id >> 8), static_cast<std::uint8_t>(id), 0, 0};
  }
  void U32(std::uint32_t v) { Put(v, 4); }
  void I32(std::int32_t v) { Put(static_cast<std::uint32_t>(v), 4); }
  void F64(double v) { Put(std::bit_cast<std::uint64_t>(v), 8); }
  void String(const std::string& s) {
    U32(static_cast<std::uint32_t>(s.size() + 1));
    out_.insert(out_.end(), s.begin(), s.end());
    out_.push_back(0);
  }
  /// Pads the body to a multiple of 4 and records the padding in the option bytes, as XTypes
  /// asks (and Cyclone does).
  std::vector<std::uint8_t> Finish() && {
    const std::size_t pad = (4 - (out_.size() - kEncapsulationSize) % 4) % 4;
    out_.insert(out_.end(), pad, 0);
    out_[3] = static_cast<std::uint8_t>(pad);
    return std::move(out_);
  }

 private:
  void Put(std::uint64_t v, std::size_t size) {
    const std::size_t align = size < max_align_ ? size : max_align_;
    while ((out_.size() - kEncapsulationSize) % align != 0) out_.push_back(0);
    for (std::size_t i = 0; i < size; ++i) {
      out_.push_back(static_cast<std::uint8_t>(big_endian_ ? v >> (8 * (size - 1 - i)) : v >> (8 * i)));
    }
  }
  bool big_endian_;
  std::size_t max_align_;
  std::vector<std::uint8_t> out_;
};

/// Checks the encapsulation header and sets up a reader of the body.
core::Result<CdrReader> OpenPayload(std::span<const std::uint8_t> payload) {
  if (payload.size() < kEncapsulationSize) {
    return core::Error{core::ErrorCode::kParse,
                       StrCat("cdr: the payload is ", std::to_string(payload.size()),
                              " bytes, shorter than its 4-byte encapsulation header at payload offset 0"),
                       core::ExtrapolationKind::kNone};
  }
  const auto id = static_cast<std::uint16_t>(payload[0] << 8 | payload[1]);
  const auto body = payload.subspan(kEncapsulationSize);
  switch (static_cast<CdrEncoding>(id)) {
    case CdrEncoding::kCdrBe: return CdrReader(body, true, 8);
    case CdrEncoding::kCdrLe: return CdrReader(body, false, 8);
    case CdrEncoding::kCdr2Be: return CdrReader(body, true, 4);
    case CdrEncoding::kCdr2Le: return CdrReader(body, false, 4);
  }
  char text[8];
  std::snprintf(text, sizeof text, "0x%04x", id);
  return core::Error{core::ErrorCode::kParse,
                     StrCat("cdr: unsupported encapsulation ", text,
                            " at payload offset 0 (expected CDR or PLAIN_CDR2, big or little endian)"),
                     core::ExtrapolationKind::kNone};
}

template <typename T>
core::Result<T> Finish(CdrReader& in, T value) {
  in.End();
  if (!in.ok()) return core::Error{core::ErrorCode::kParse, in.error(), core::ExtrapolationKind::kNone};
  return value;
}

// The smallest serialised element of each sequence: the fixed fields plus two empty strings.
constexpr std::size_t kMinRosTransform = 4 + 4 + 4 + 1 + 4 + 1 + 7 * 8;
constexpr std::size_t kMinWireTransform = 4 + 4 + 4 + 1 + 4 + 1 + 7 * 8;

}  // namespace

core::Result<RosTfMessage> DecodeRosTfMessage(std::span<const std::uint8_t> payload) {
  core::Result<CdrReader> opened = OpenPayload(payload);
  if (!opened) return opened.error();
  CdrReader& in = *opened;
  RosTfMessage m;
  const std::uint32_t n = in.SequenceLength("transforms", kMinRosTransform);
  m.transforms.reserve(n);
  for (std::uint32_t i = 0; i < n && in.ok(); ++i) {
    RosTransformStamped t;
    t.stamp.sec = in.I32("header.stamp.sec");
    t.stamp.nanosec = in.U32("header.stamp.nanosec");
    t.frame_id = in.String("header.frame_id");
    t.child_frame_id = in.String("child_frame_id");
    t.tx = in.F64("transform.translation.x");
    t.ty = in.F64("transform.translation.y");
    t.tz = in.F64("transform.translation.z");
    t.qx = in.F64("transform.rotation.x");
    t.qy = in.F64("transform.rotation.y");
    t.qz = in.F64("transform.rotation.z");
    t.qw = in.F64("transform.rotation.w");
    m.transforms.push_back(std::move(t));
  }
  return Finish(in, std::move(m));
}

core::Result<WireTransformBatch> DecodeWireTransformBatch(std::span<const std::uint8_t> payload) {
  core::Result<CdrReader> opened = OpenPayload(payload);
  if (!opened) return opened.error();
  CdrReader& in = *opened;
  WireTransformBatch b;
  b.authority = in.String("authority");
  const std::uint32_t n = in.SequenceLength("transforms", kMinWireTransform);
  b.transforms.reserve(n);
  for (std::uint32_t i = 0; i < n && in.ok(); ++i) {
    WireStampedTransform t;
    t.stamp.sec = in.I32("stamp.sec");
    t.stamp.nanosec = in.U32("stamp.nanosec");
    t.parent_frame = in.String("parent_frame");
    t.child_frame = in.String("child_frame");
    t.tx = in.F64("X_parent_child.translation.x");
    t.ty = in.F64("X_parent_child.translation.y");
    t.tz = in.F64("X_parent_child.translation.z");
    t.qw = in.F64("X_parent_child.rotation.w");
    t.qx = in.F64("X_parent_child.rotation.x");
    t.qy = in.F64("X_parent_child.rotation.y");
    t.qz = in.F64("X_parent_child.rotation.z");
    b.transforms.push_back(std::move(t));
  }
  return Finish(in, std::move(b));
}

std::vector<std::uint8_t> EncodeRosTfMessage(const RosTfMessage& message, CdrEncoding encoding) {
  CdrWriter out(encoding);
  out.U32(static_cast<std::uint32_t>(message.transforms.size()));
  for (const RosTransformStamped& t : message.transforms) {
    out.I32(t.stamp.sec);
    out.U32(t.stamp.nanosec);
    out.String(t.frame_id);
    out.String(t.child_frame_id);
    for (double v : {t.tx, t.ty, t.tz, t.qx, t.qy, t.qz, t.qw}) out.F64(v);
  }
  return std::move(out).Finish();
}

std::vector<std::uint8_t> EncodeWireTransformBatch(const WireTransformBatch& batch, CdrEncoding encoding) {
  CdrWriter out(encoding);
  out.String(batch.authority);
  out.U32(static_cast<std::uint32_t>(batch.transforms.size()));
  for (const WireStampedTransform& t : batch.transforms) {
    out.I32(t.stamp.sec);
    out.U32(t.stamp.nanosec);
    out.String(t.parent_frame);
    out.String(t.child_frame);
    for (double v : {t.tx, t.ty, t.tz, t.qw, t.qx, t.qy, t.qz}) out.F64(v);
  }
  return std::move(out).Finish();
}

}  // namespace framegraph::recording
