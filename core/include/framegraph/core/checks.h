#pragma once

// Value checks that every entry point applies to numbers from outside, with the request
// contract's texts: the JSON codec while parsing, core::Execute for every transport (so a request
// from the DDS wire, which can carry NaN, is refused exactly as a JSON line would be).

#include <string_view>

#include "framegraph/core/result.h"

namespace framegraph::core {

/// Ok if `value` is finite; otherwise kInvalidArgument naming the field by its contract path:
///   field "translation.x" must be finite, got nan
Status CheckFinite(double value, std::string_view field);

}  // namespace framegraph::core
