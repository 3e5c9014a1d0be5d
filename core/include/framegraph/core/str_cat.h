#pragma once

#include <string>
#include <string_view>

namespace framegraph::core {

/// The pieces appended into one string, e.g. StrCat("f", std::to_string(i)).
///
/// Use it instead of `"literal" + std::string`: g++ 12 at -O3 inlines that operator+ into a
/// memcpy it then misreports under -Wrestrict (GCC bug 105329), and warnings are errors here, so
/// a Release build would fail. Appending does not trip it.
template <typename... Pieces>
std::string StrCat(const Pieces&... pieces) {
  std::string out;
  (out.append(std::string_view(pieces)), ...);
  return out;
}

}  // namespace framegraph::core
