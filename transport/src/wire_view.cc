#include "wire_view.h"

#include <bit>
#include <cstring>

namespace framegraph::transport {
namespace {

// Op's discriminators for the two kinds read here (idl/framegraph.idl).
constexpr std::uint32_t kLookupOp = 2;
constexpr std::uint32_t kCanTransformOp = 3;
// ResultBody's (transport::ResultShape): with a member, and without one (no case in the union).
constexpr std::uint32_t kErrorResult = 0;
constexpr std::uint32_t kSetResult = 1;
constexpr std::uint32_t kLookupResult = 2;
constexpr std::uint32_t kCanTransformResult = 3;
constexpr std::uint32_t kStreamResult = 10;
constexpr std::uint32_t kPongResult = 11;

/// Plain CDR (XCDR1) reading: each primitive at a multiple of its size from the start of the data,
/// strings as a uint32 length counting the terminating NUL, then the bytes. Every read is bounded
/// by the data's size: Cyclone has checked the sample already, this does not rely on it.
class CdrCursor {
 public:
  CdrCursor(const unsigned char* data, std::size_t size) : data_(data), size_(size) {}

  template <class T>
  bool Read(T* out) {
    pos_ = (pos_ + sizeof(T) - 1) & ~(sizeof(T) - 1);
    if (pos_ > size_ || size_ - pos_ < sizeof(T)) return false;
    std::memcpy(out, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }

  /// The string in place; as Cyclone's deserialiser hands it over, its C string ends at its first
  /// NUL. The IDL's C type has no const: nothing writes through it.
  bool String(char** out) {
    std::uint32_t n = 0;
    if (!Read(&n) || n == 0 || size_ - pos_ < n || data_[pos_ + n - 1] != 0) return false;
    *out = const_cast<char*>(reinterpret_cast<const char*>(data_ + pos_));
    pos_ += n;
    return true;
  }

  bool Time(framegraph_wire_TimeValue* t) { return Read(&t->sec) && Read(&t->nanosec); }

 private:
  const unsigned char* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// The encapsulation header: identifier CDR_LE (0x0001, big-endian on the wire), 2 option bytes.
bool PlainLittleEndianCdr(const unsigned char* ser, std::size_t size) {
  if constexpr (std::endian::native != std::endian::little) return false;
  return size >= 4 && ser[0] == 0x00 && ser[1] == 0x01;
}

bool ReadError(CdrCursor& in, framegraph_wire_ErrorInfo* e) {
  return in.Read(&e->code) && in.String(&e->message) && in.Read(&e->extrapolation);
}

bool ReadDoubles(CdrCursor& in, double* a, double* b, double* c) { return in.Read(a) && in.Read(b) && in.Read(c); }

bool ReadTransform(CdrCursor& in, framegraph_wire_Transform3* t) {
  return ReadDoubles(in, &t->translation.x, &t->translation.y, &t->translation.z) && in.Read(&t->rotation.w) &&
         ReadDoubles(in, &t->rotation.x, &t->rotation.y, &t->rotation.z);
}

bool ReadQuery(CdrCursor& in, framegraph_wire_QueryArgs* q, framegraph_wire_TimeTravelArgs* travel) {
  std::uint32_t travels = 0;
  if (!in.String(&q->target) || !in.String(&q->source) || !in.Time(&q->time) || !in.Read(&travels)) return false;
  if (travels > 1) return false;  // sequence<TimeTravelArgs, 1>
  q->time_travel._maximum = travels;
  q->time_travel._length = travels;
  q->time_travel._buffer = travels == 1 ? travel : nullptr;
  q->time_travel._release = false;
  return travels == 0 || (in.Time(&travel->source_time) && in.String(&travel->fixed_frame));
}

}  // namespace

bool RequestView::Read(const unsigned char* ser, std::size_t size) {
  if (ser == nullptr || !PlainLittleEndianCdr(ser, size)) return false;
  CdrCursor in(ser + 4, size - 4);
  framegraph_wire_RequestHeader header{};
  std::uint32_t n = 0;
  if (!in.Read(&header.client_hi) || !in.Read(&header.client_lo) || !in.Read(&header.seq) || !in.Read(&n)) return false;
  if (n > kMaxOps) return false;
  for (std::uint32_t i = 0; i < n; ++i) {
    framegraph_wire_Op& op = ops_[i];
    if (!in.Read(&op._d)) return false;
    framegraph_wire_QueryArgs* query = nullptr;
    if (op._d == kLookupOp) {
      query = &op._u.lookup;
    } else if (op._d == kCanTransformOp) {
      query = &op._u.can_transform;
    } else {
      return false;
    }
    if (!ReadQuery(in, query, &time_travel_[i])) return false;
  }
  request_.header = header;
  request_.ops._maximum = n;
  request_.ops._length = n;
  request_.ops._buffer = ops_.data();
  request_.ops._release = false;
  return true;
}

bool ReplyView::Read(const unsigned char* ser, std::size_t size) {
  if (ser == nullptr || !PlainLittleEndianCdr(ser, size)) return false;
  CdrCursor in(ser + 4, size - 4);
  std::uint32_t n = 0;
  if (!in.Read(&reply_.client_hi) || !in.Read(&reply_.client_lo) || !in.Read(&reply_.seq) || !in.Read(&n)) {
    return false;
  }
  if (n > kMaxResults) return false;
  for (std::uint32_t i = 0; i < n; ++i) {
    framegraph_wire_ResultBody& r = results_[i];
    if (!in.Read(&r._d)) return false;
    switch (r._d) {
      case kErrorResult:
        if (!ReadError(in, &r._u.error)) return false;
        break;
      case kLookupResult:
        if (!in.Time(&r._u.lookup.stamp) || !ReadTransform(in, &r._u.lookup.transform)) return false;
        break;
      case kCanTransformResult: {
        std::uint32_t reasons = 0;
        if (!in.Read(&reasons) || reasons > 1) return false;  // sequence<ErrorInfo, 1>
        auto& seq = r._u.can_transform.reason;
        seq._maximum = reasons;
        seq._length = reasons;
        seq._buffer = reasons == 1 ? &reasons_[i] : nullptr;
        seq._release = false;
        if (reasons == 1 && !ReadError(in, &reasons_[i])) return false;
        break;
      }
      case kSetResult:
      case kStreamResult:
      case kPongResult:
        break;  // no member in the union
      default:
        return false;
    }
  }
  reply_.results._maximum = n;
  reply_.results._length = n;
  reply_.results._buffer = results_.data();
  reply_.results._release = false;
  return true;
}

}  // namespace framegraph::transport
