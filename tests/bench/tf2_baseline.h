#pragma once

// A thin wrapper over ROS 1 tf2::BufferCore for the benchmark. ROS 1 message headers do not
// compile as C++20 (std::allocator<void>::rebind), so the wrapper's .cc is built as C++17 and
// nothing of tf2 appears here. Non-copyable.

#include <memory>
#include <string>

namespace framegraph::bench {

class Tf2Baseline {
 public:
  explicit Tf2Baseline(double cache_time_s = 10.0);
  ~Tf2Baseline();
  Tf2Baseline(const Tf2Baseline&) = delete;
  Tf2Baseline& operator=(const Tf2Baseline&) = delete;

  /// q is w, x, y, z. Returns setTransform's result.
  bool Insert(const std::string& parent, const std::string& child, double t_s, const double* p, const double* q);
  /// lookupTransform(target, source, t) translation x; t = 0 is the latest. Throws tf2's exceptions.
  double LookupX(const std::string& target, const std::string& source, double t_s) const;
  /// Full lookup without throwing: false and *error on failure; else *stamp_s, p (x, y, z),
  /// q (w, x, y, z). Used by the cross-check test.
  bool TryLookup(const std::string& target, const std::string& source, double t_s, double* stamp_s, double* p,
                 double* q, std::string* error) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::bench
