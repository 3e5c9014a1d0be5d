#pragma once

// A minimal "--name value" parser for the small load-test probes (framegraph-tf2-listener,
// framegraph-scale, framegraph-udp-floor, framegraph-cache-bounce). CLI11's headers trip GCC 12's
// -Wnull-dereference in these translation units, and warnings are errors in project code.
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace framegraph::load {

/// The whole of `text` as an integer in [lo, hi], or nothing.
inline std::optional<int> IntIn(std::string_view text, int lo, int hi) {
  int v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v < lo || v > hi) return std::nullopt;
  return v;
}

/// "--name needs an integer in [lo, hi], got 'text'".
inline std::string IntInComplaint(const std::string& name, std::string_view text, int lo, int hi) {
  return "--" + name + " needs an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" +
         std::string(text) + "'";
}

class Args {
 public:
  /// Parses argv[first..]: every argument is "--name value". Unknown names are an error later.
  Args(int argc, char** argv, int first) {
    for (int i = first; i < argc; ++i) {
      std::string a = argv[i];
      if (a.rfind("--", 0) != 0 || i + 1 >= argc) {
        bad_ = "expected --name value, got '" + a + "'";
        return;
      }
      values_[a.substr(2)] = argv[++i];
    }
  }
  std::string Str(const std::string& name, const std::string& fallback) {
    used_[name] = true;
    auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }
  double Num(const std::string& name, double fallback) {
    used_[name] = true;
    auto it = values_.find(name);
    if (it == values_.end()) return fallback;
    char* end = nullptr;
    const double v = std::strtod(it->second.c_str(), &end);
    if (end == nullptr || *end != '\0') bad_ = "--" + name + ": not a number: " + it->second;
    return v;
  }
  /// An integer in [lo, hi]; anything else is an error (IntInComplaint).
  int Int(const std::string& name, int fallback, int lo, int hi) {
    used_[name] = true;
    auto it = values_.find(name);
    if (it == values_.end()) return fallback;
    const std::optional<int> v = IntIn(it->second, lo, hi);
    if (!v && bad_.empty()) bad_ = IntInComplaint(name, it->second, lo, hi);
    return v.value_or(fallback);
  }
  /// Empty when every argument was well-formed and known; else the complaint.
  std::string Error() const {
    if (!bad_.empty()) return bad_;
    for (const auto& [k, v] : values_) {
      if (used_.count(k) == 0) return "unknown option --" + k;
    }
    return {};
  }

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> used_;
  std::string bad_;
};

}  // namespace framegraph::load
