#include "framegraph/server/status_page.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "framegraph/server/graphviz.h"
#include "framegraph/server/metrics.h"

namespace framegraph::server {
namespace {

/// Text for a Graphviz HTML-like label.
std::string HtmlEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

// The page (self-contained: no external stylesheet, script, font or image). It reads only its own
// endpoints, by relative URL, and writes every server-provided string with textContent, never as
// markup. The SVG comes from Graphviz, which escapes the frame names it draws.
constexpr std::string_view kPage = R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>framegraph status</title>
<style>
  body { font-family: Helvetica, Arial, sans-serif; margin: 1.2em; color: #1d2733; background: #fafbfc; }
  h1 { font-size: 1.3em; margin: 0 0 0.2em 0; }
  #summary { color: #4a5868; margin-bottom: 0.8em; font-size: 0.92em; }
  #error { color: #a11; font-weight: bold; }
  #layout { display: flex; flex-wrap: wrap; gap: 1.5em; align-items: flex-start; }
  #tree { background: #fff; border: 1px solid #d5dbe2; border-radius: 6px; padding: 0.5em; min-width: 20em; }
  #tree svg { max-width: 100%; height: auto; }
  #tree-note { color: #6b7785; font-size: 0.85em; }
  table { border-collapse: collapse; background: #fff; font-size: 0.9em; }
  th, td { border: 1px solid #d5dbe2; padding: 0.25em 0.6em; text-align: left; }
  th { background: #eef2f6; }
  td.num { text-align: right; font-variant-numeric: tabular-nums; }
  tr.static td.kind { color: #2a5b9a; font-weight: bold; }
  tr.stale td.age { color: #a11; font-weight: bold; }
  .legend span { display: inline-block; padding: 0 0.5em; margin-right: 0.4em; border-radius: 3px; font-size: 0.8em; }
</style>
</head>
<body>
<h1>framegraph</h1>
<div id="summary">connecting&hellip;</div>
<div id="error"></div>
<div id="layout">
  <div id="tree"><div id="tree-svg"></div><div id="tree-note"></div>
    <div class="legend"><span style="background:#d8e4f2">static</span><span style="background:#c9efd1">fresh &lt; 1 s</span><span style="background:#fbe7b0">1-5 s</span><span style="background:#f6c4c4">older</span></div>
  </div>
  <table id="frames">
    <thead><tr><th>frame</th><th>parent</th><th>kind</th><th>rate [Hz]</th><th>age [s]</th><th>samples</th><th>authority</th></tr></thead>
    <tbody></tbody>
  </table>
</div>
<script>
"use strict";
let drawnVersion = null;
let frames = [];

function cell(row, text, cls) {
  const td = document.createElement("td");
  td.textContent = text;
  if (cls) td.className = cls;
  row.appendChild(td);
}
function fixed(x, digits) { return x === null || x === undefined ? "" : x.toFixed(digits); }
function ageClass(f) {
  if (f.static) return "static";
  if (!f.has_data || f.age_s === null) return "none";
  return f.age_s < 1 ? "fresh" : f.age_s < 5 ? "late" : "stale";
}
const fills = { static: "#d8e4f2", fresh: "#c9efd1", late: "#fbe7b0", stale: "#f6c4c4", none: "#ffffff" };

function renderTable() {
  const body = document.querySelector("#frames tbody");
  const rows = [];
  for (const f of frames) {
    const tr = document.createElement("tr");
    tr.className = ageClass(f);
    tr.dataset.frame = f.name;
    cell(tr, "\u00a0".repeat(2 * f.depth) + f.name, "name");
    cell(tr, f.parent, "parent");
    cell(tr, f.static ? "static" : f.has_data ? "dynamic" : "root", "kind");
    cell(tr, fixed(f.rate_hz, 1), "num rate");
    cell(tr, fixed(f.age_s, 3), "num age");
    cell(tr, f.has_data ? String(f.samples) : "", "num");
    cell(tr, f.authority, "authority");
    rows.push(tr);
  }
  body.replaceChildren(...rows);
}

// Writes each drawn frame's live rate and age into its node (the second line of its label) and
// colours it by age. Graphviz puts the node's name in its <title>.
function paintTree() {
  const byName = new Map(frames.map(f => [f.name, f]));
  for (const g of document.querySelectorAll("#tree-svg g.node")) {
    const title = g.querySelector("title");
    const f = title ? byName.get(title.textContent) : undefined;
    if (!f) continue;
    const shape = g.querySelector("ellipse, polygon, path");
    if (shape) shape.setAttribute("fill", fills[ageClass(f)]);
    const texts = g.querySelectorAll("text");
    if (!f.static && f.has_data && texts.length > 1) {
      texts[texts.length - 1].textContent = fixed(f.rate_hz, 1) + " Hz  " + fixed(f.age_s, 2) + " s";
    }
  }
}

async function loadTree(version) {
  const response = await fetch("graph.svg?v=" + encodeURIComponent(version), { cache: "no-store" });
  const text = await response.text();
  const holder = document.getElementById("tree-svg");
  if (!response.ok) {
    holder.textContent = "";
    document.getElementById("tree-note").textContent = "no drawing: " + text;
    drawnVersion = version;  // retried when the shape changes, or on reload
    return;
  }
  const doc = new DOMParser().parseFromString(text, "image/svg+xml");
  const svg = doc.documentElement;
  if (svg.nodeName !== "svg") throw new Error("graph.svg is not SVG");
  holder.replaceChildren(document.importNode(svg, true));
  drawnVersion = version;
}

async function refresh() {
  try {
    const response = await fetch("status.json", { cache: "no-store" });
    if (!response.ok) throw new Error("status.json: HTTP " + response.status);
    const s = await response.json();
    frames = s.frames;
    document.getElementById("summary").textContent =
      "server " + s.server_id + " \u00b7 domain " + s.domain + " \u00b7 version " + s.version + " \u00b7 " +
      s.frames_total + " frames \u00b7 " + s.clients + " clients \u00b7 " + s.requests_per_s.toFixed(0) +
      " requests/s \u00b7 " + s.transforms_per_s.toFixed(0) + " transforms/s";
    let note = "";
    if (s.frames_listed < s.frames_total) note += "table lists " + s.frames_listed + " of " + s.frames_total + " frames. ";
    if (s.drawing_capped) note += "drawing shows the first " + s.frames_drawn + " frames in tree order.";
    document.getElementById("tree-note").textContent = note;
    renderTable();
    if (s.graph_version !== drawnVersion) await loadTree(s.graph_version);
    paintTree();
    document.getElementById("error").textContent = "";
  } catch (e) {
    document.getElementById("error").textContent = "cannot reach framegraphd: " + e.message;
  }
}

async function loop() {
  await refresh();
  setTimeout(loop, 1000);
}
loop();
</script>
</body>
</html>
)html";

}  // namespace

std::string_view StatusPageHtml() { return kPage; }

std::vector<StatusFrame> TreeOrder(const std::vector<core::FrameInfo>& frames) {
  std::map<std::string, const core::FrameInfo*> by_name;
  for (const auto& f : frames) by_name.emplace(f.name, &f);
  std::map<std::string, std::vector<std::string>> children;  // sorted by parent, then name
  std::set<std::string> roots;
  for (const auto& f : frames) {
    if (f.parent.empty()) {
      roots.insert(f.name);
    } else {
      children[f.parent].push_back(f.name);
      if (by_name.count(f.parent) == 0) roots.insert(f.parent);  // a parent with no data of its own
    }
  }
  for (auto& [parent, names] : children) std::sort(names.begin(), names.end());

  std::vector<StatusFrame> out;
  out.reserve(frames.size() + roots.size());
  std::set<std::string> placed;
  // Depth first with an explicit stack: a 10,000-frame chain must not recurse 10,000 deep.
  std::vector<std::pair<std::string, int>> stack;
  const auto walk = [&](const std::string& root) {
    stack.emplace_back(root, 0);
    while (!stack.empty()) {
      auto [name, depth] = std::move(stack.back());
      stack.pop_back();
      if (!placed.insert(name).second) continue;
      StatusFrame sf;
      if (auto it = by_name.find(name); it != by_name.end()) {
        sf.info = *it->second;
      } else {
        sf.info.name = name;
        sf.has_data = false;
      }
      sf.depth = depth;
      out.push_back(std::move(sf));
      if (auto it = children.find(name); it != children.end()) {
        for (auto c = it->second.rbegin(); c != it->second.rend(); ++c) stack.emplace_back(*c, depth + 1);
      }
    }
  };
  for (const auto& root : roots) walk(root);
  for (const auto& f : frames) {
    if (placed.count(f.name) == 0) walk(f.name);  // on a cycle: no root reaches it
  }
  return out;
}

std::optional<double> RateHz(const core::FrameInfo& frame) {
  if (frame.is_static || frame.sample_count < 2 || frame.latest_stamp <= frame.oldest_stamp) return std::nullopt;
  const double span_s = std::chrono::duration<double>(frame.latest_stamp - frame.oldest_stamp).count();
  return static_cast<double>(frame.sample_count - 1) / span_s;
}

std::string StatusDot(const std::vector<StatusFrame>& ordered, std::size_t max_drawn) {
  const std::size_t drawn = std::min(max_drawn, ordered.size());
  std::string out =
      "digraph framegraph {\n"
      "  graph [rankdir=TB, bgcolor=\"transparent\", fontname=\"Helvetica\", fontsize=10, nodesep=0.3, ranksep=0.45";
  if (drawn < ordered.size()) {
    out += ", labelloc=b, label=" + DotQuote("showing " + std::to_string(drawn) + " of " +
                                             std::to_string(ordered.size()) + " frames");
  }
  out +=
      "];\n"
      "  node [fontname=\"Helvetica\", fontsize=11, style=filled, fillcolor=\"#ffffff\", color=\"#5b6b7c\"];\n"
      "  edge [color=\"#5b6b7c\", arrowsize=0.7];\n";
  std::set<std::string_view> shown;
  for (std::size_t i = 0; i < drawn; ++i) shown.insert(ordered[i].info.name);
  for (std::size_t i = 0; i < drawn; ++i) {
    const StatusFrame& f = ordered[i];
    const std::string name = HtmlEscape(f.info.name);
    out += "  " + DotQuote(f.info.name);
    if (!f.has_data) {
      out += " [shape=ellipse, style=\"dashed\", label=<<B>" + name + "</B>>];\n";
    } else if (f.info.is_static) {
      out += " [shape=box, style=\"rounded,filled\", fillcolor=\"#d8e4f2\", label=<<B>" + name +
             "</B><BR/><FONT POINT-SIZE=\"9\">static</FONT>>];\n";
    } else {
      // The second line is a placeholder as wide as what the page writes there ("50.0 Hz  0.02 s").
      out += " [shape=ellipse, label=<<B>" + name + "</B><BR/><FONT POINT-SIZE=\"9\">000.0 Hz  00.00 s</FONT>>];\n";
    }
  }
  for (std::size_t i = 0; i < drawn; ++i) {
    const StatusFrame& f = ordered[i];
    if (f.info.parent.empty() || shown.count(f.info.parent) == 0) continue;
    out += "  " + DotQuote(f.info.parent) + " -> " + DotQuote(f.info.name);
    out += f.info.is_static ? " [style=dashed];\n" : ";\n";
  }
  return out + "}\n";
}

std::string GraphVersion(std::string_view dot_text) {
  std::uint64_t h = 1469598103934665603ull;
  for (char c : dot_text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string StatusJson(const StatusHeader& header, const std::vector<StatusFrame>& ordered, core::TimePoint now,
                       std::size_t max_listed, std::string_view graph_version, std::size_t max_drawn) {
  nlohmann::json j;
  j["server_id"] = header.server_id;
  j["domain"] = header.domain;
  j["version"] = std::string(ServerVersion());
  j["now"] = core::ToSeconds(now);
  j["clients"] = header.clients;
  j["requests_total"] = header.requests_total;
  j["requests_per_s"] = header.requests_per_s;
  j["transforms_per_s"] = header.transforms_per_s;
  j["graph_version"] = std::string(graph_version);
  j["frames_total"] = ordered.size();
  const std::size_t listed = std::min(max_listed, ordered.size());
  j["frames_listed"] = listed;
  j["frames_drawn"] = std::min(max_drawn, ordered.size());
  j["drawing_capped"] = max_drawn < ordered.size();
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < listed; ++i) {
    const StatusFrame& f = ordered[i];
    nlohmann::json o;
    o["name"] = f.info.name;
    o["parent"] = f.info.parent;
    o["depth"] = f.depth;
    o["static"] = f.info.is_static;
    o["has_data"] = f.has_data;
    o["samples"] = f.info.sample_count;
    o["authority"] = f.info.authority;
    const std::optional<double> rate = RateHz(f.info);
    o["rate_hz"] = rate ? nlohmann::json(*rate) : nlohmann::json(nullptr);
    if (f.has_data && !f.info.is_static) {
      o["age_s"] = std::chrono::duration<double>(now - f.info.latest_stamp).count();
    } else {
      o["age_s"] = nullptr;
    }
    list.push_back(std::move(o));
  }
  j["frames"] = std::move(list);
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace framegraph::server
