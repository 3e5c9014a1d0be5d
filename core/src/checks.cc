#include "framegraph/core/checks.h"

#include <cmath>

#include "framegraph/core/format.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::core {

Status CheckFinite(double value, std::string_view field) {
  if (std::isfinite(value)) return Ok{};
  return InvalidArgument(StrCat("field \"", field, "\" must be finite, got ", FormatNumber(value)));
}

}  // namespace framegraph::core
