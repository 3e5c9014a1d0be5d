#pragma once

#include <string>

namespace framegraph::core::internal {

/// Short human-readable form of a number for error messages: 3 significant digits ("3.2e-14",
/// "0.03"), "nan", "inf". Defined in rotation.cc.
std::string FormatNumber(double value);

}  // namespace framegraph::core::internal
