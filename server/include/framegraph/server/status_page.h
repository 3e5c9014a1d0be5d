#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/service.h"

namespace framegraph::server {

/// The live status page (GET /): one self-contained HTML document (inline CSS and JavaScript, no
/// external assets, so it works offline) that polls /status.json every second, lists every frame
/// with its parent, rate and age, and shows the frame tree as SVG from /graph.svg, which it
/// fetches again only when the tree's shape changes (`graph_version`). The drawing is laid out
/// once per shape; the page writes each frame's live rate and age into its node and colours it
/// by age, so a steady tree costs no Graphviz run at all.
std::string_view StatusPageHtml();

/// A frame as the page shows it: a frame with data (core::FrameInfo), or a root that only appears
/// as a parent (has_data false: "map" when nothing places map in another frame).
struct StatusFrame {
  core::FrameInfo info;
  bool has_data = true;
  int depth = 0;
};

/// The frames in tree order: roots by name, each followed depth-first by its children by name.
/// Parents without data of their own become roots. Frames on a cycle (possible only in a racing
/// listing) come last.
std::vector<StatusFrame> TreeOrder(const std::vector<core::FrameInfo>& frames);

/// The data rate of a dynamic frame over its cached history: (samples - 1) / (newest - oldest);
/// nullopt for a static frame or fewer than two samples.
std::optional<double> RateHz(const core::FrameInfo& frame);

/// The tree as Graphviz text for the page: at most `max_drawn` frames (the first in tree order;
/// the graph's label says how many of how many), static frames drawn as filled boxes, dynamic
/// ones as ellipses with a placeholder line the page fills in. Depends on the tree's shape only
/// (names, parents, static or not), never on stamps, so its text, and the SVG cached for it,
/// change only when the shape does.
std::string StatusDot(const std::vector<StatusFrame>& ordered, std::size_t max_drawn);

/// What the page shows besides the frames.
struct StatusHeader {
  std::string server_id;
  std::uint32_t domain = 0;
  std::uint64_t clients = 0;
  std::uint64_t requests_total = 0;
  double requests_per_s = 0;
  double transforms_per_s = 0;
};

/// /status.json: the header, `graph_version` (a hash of StatusDot's text), `drawing_capped`, and
/// at most `max_listed` frames in tree order with their parent, static flag, rate, age at `now`
/// (seconds since the newest stamp), samples and authority.
std::string StatusJson(const StatusHeader& header, const std::vector<StatusFrame>& ordered, core::TimePoint now,
                       std::size_t max_listed, std::string_view graph_version, std::size_t max_drawn);

/// A short stable text naming `dot_text` (hex of a 64-bit FNV-1a hash).
std::string GraphVersion(std::string_view dot_text);

}  // namespace framegraph::server
