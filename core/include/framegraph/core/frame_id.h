#pragma once

#include <cstdint>

namespace framegraph::core {

/// An interned frame name, as tf2's CompactFrameID: code inside the core works with these, and
/// strings appear only at the edges. Ids are dense, start at 1, and are never reused within one
/// FrameGraph (a removed frame that comes back gets a new id).
using FrameId = std::uint32_t;

/// "No frame": the parent of a root, or of a frame that has no data.
inline constexpr FrameId kNoFrame = 0;

}  // namespace framegraph::core
