#pragma once

// A minimal "--name value" parser for the small load-test probes (framegraph-tf2-listener,
// framegraph-scale). CLI11's headers trip GCC 12's -Wnull-dereference in these translation
// units, and warnings are errors in project code.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

namespace framegraph::load {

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
