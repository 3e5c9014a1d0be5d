#include "frames_command.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

namespace framegraph::cli {
namespace {

// Rate over the samples the server holds; "" when it cannot be told (static, or one sample).
std::string RateText(const core::FrameInfo& f) {
  if (f.is_static) return "static";
  if (f.sample_count < 2 || f.latest_stamp <= f.oldest_stamp) return "-";
  const double span_s = core::ToSeconds(f.latest_stamp - f.oldest_stamp);
  return Fixed(static_cast<double>(f.sample_count - 1) / span_s, 1) + " Hz";
}

std::string AgeText(const core::FrameInfo& f, core::TimePoint now) {
  if (f.sample_count == 0) return "-";
  return Fixed(core::ToSeconds(now - f.latest_stamp), 3) + " s";
}

// Children per parent, and the roots (frames with no parent, or whose parent is not listed).
struct Tree {
  std::map<std::string, const core::FrameInfo*> by_name;
  std::map<std::string, std::vector<std::string>> children;
  std::vector<std::string> roots;
};

Tree MakeTree(const std::vector<core::FrameInfo>& frames) {
  Tree tree;
  for (const core::FrameInfo& f : frames) tree.by_name[f.name] = &f;
  std::set<std::string> roots;
  for (const core::FrameInfo& f : frames) {
    if (f.parent.empty()) {
      roots.insert(f.name);
    } else {
      tree.children[f.parent].push_back(f.name);
      if (tree.by_name.count(f.parent) == 0) roots.insert(f.parent);
    }
  }
  for (auto& [parent, kids] : tree.children) std::sort(kids.begin(), kids.end());
  tree.roots.assign(roots.begin(), roots.end());
  return tree;
}

}  // namespace

void PrintFrameTree(const std::vector<core::FrameInfo>& frames, core::TimePoint now, std::ostream& out) {
  if (frames.empty()) {
    out << "(no frames)\n";
    return;
  }
  const Tree tree = MakeTree(frames);
  char line[512];
  std::snprintf(line, sizeof line, "%-32s %-20s %-10s %8s  %-21s %s\n", "FRAME", "PARENT", "RATE", "SAMPLES",
                "LATEST STAMP", "AGE");
  out << line;
  std::set<std::string> visited;  // guards against a (server-side impossible) loop
  std::function<void(const std::string&, int)> print = [&](const std::string& name, int depth) {
    if (!visited.insert(name).second) return;
    const std::string label = std::string(static_cast<std::size_t>(depth) * 2, ' ') + name;
    const auto it = tree.by_name.find(name);
    if (it == tree.by_name.end() || it->second->sample_count == 0) {
      std::snprintf(line, sizeof line, "%-32s %-20s %-10s %8s  %-21s %s\n", label.c_str(), "(root)", "-", "-", "-",
                    "-");
    } else {
      const core::FrameInfo& f = *it->second;
      std::snprintf(line, sizeof line, "%-32s %-20s %-10s %8zu  %-21s %s\n", label.c_str(),
                    f.parent.empty() ? "(root)" : f.parent.c_str(), RateText(f).c_str(), f.sample_count,
                    StampText(f.latest_stamp).c_str(), AgeText(f, now).c_str());
    }
    out << line;
    const auto kids = tree.children.find(name);
    if (kids == tree.children.end()) return;
    for (const std::string& child : kids->second) print(child, depth + 1);
  };
  for (const std::string& root : tree.roots) print(root, 0);
}

std::string FrameTreeDot(const std::vector<core::FrameInfo>& frames, core::TimePoint now) {
  auto quoted = [](const std::string& s) {
    std::string q = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') q += '\\';
      q += c;
    }
    return q + "\"";
  };
  std::ostringstream dot;
  dot << "digraph frames {\n  rankdir=TB;\n  node [shape=box, fontname=\"Helvetica\"];\n"
      << "  label=" << quoted("framegraph frames at " + StampText(now)) << ";\n";
  const Tree tree = MakeTree(frames);
  std::set<std::string> nodes;
  for (const core::FrameInfo& f : frames) {
    nodes.insert(f.name);
    if (!f.parent.empty()) nodes.insert(f.parent);
  }
  for (const std::string& n : nodes) dot << "  " << quoted(n) << ";\n";
  for (const core::FrameInfo& f : frames) {
    if (f.parent.empty()) continue;
    std::string label = RateText(f) + "\\nlatest " + StampText(f.latest_stamp) + "\\nage " + AgeText(f, now);
    if (!f.authority.empty()) label += "\\nby " + f.authority;
    std::string escaped;
    for (char c : label) {
      if (c == '"') escaped += '\\';
      escaped += c;
    }
    dot << "  " << quoted(f.parent) << " -> " << quoted(f.name) << " [label=\"" << escaped << "\"];\n";
  }
  dot << "}\n";
  return dot.str();
}

CLI::App* FramesCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "frames", "Print the service's frame tree: parent, rate, sample count, latest stamp and age per frame.");
  dot_option_ = app->add_option("--dot", dot_file_, "Write Graphviz instead: to stdout, or to FILE if given")
                    ->expected(0, 1);
  app->add_option("--png", png_file_, "Render the tree to FILE (PNG) with graphviz's dot");
  flags_.Add(app, "Seconds to wait for the service");
  app->footer(
      "Rates are measured over the samples the server keeps (its cache time): (samples-1)/(latest-oldest).\n"
      "Examples:\n  framegraph frames\n  framegraph frames --dot | dot -Tsvg > frames.svg\n"
      "  framegraph frames --png frames.png");
  return app;
}

int FramesCommand::Run() {
  std::unique_ptr<client::Client> client = ConnectToServer(flags_, "frames");
  if (client == nullptr) return 1;
  core::Result<std::vector<core::FrameInfo>> frames = client->ListFrames(flags_.timeout());
  if (!frames) {
    std::cerr << "framegraph frames: " << core::ToString(frames.error().code) << ": " << frames.error().message
              << '\n';
    return 1;
  }
  const core::TimePoint now = Now();
  const bool want_dot = dot_option_->count() > 0;
  if (!want_dot && png_file_.empty()) {
    PrintFrameTree(*frames, now, std::cout);
    return 0;
  }
  const std::string dot = FrameTreeDot(*frames, now);
  if (want_dot) {
    if (dot_file_.empty()) {
      std::cout << dot;
    } else {
      std::ofstream file(dot_file_);
      file << dot;
      if (!file) {
        std::cerr << "framegraph frames: cannot write " << dot_file_ << '\n';
        return 1;
      }
    }
  }
  if (!png_file_.empty()) {
    // The file name goes through the shell: quote it (single quotes, with ' escaped).
    std::string quoted = "'";
    for (char c : png_file_) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    quoted += "'";
    const std::string command = "dot -Tpng -o " + quoted;
    FILE* pipe = popen(command.c_str(), "w");
    if (pipe == nullptr) {
      std::cerr << "framegraph frames: cannot run graphviz dot\n";
      return 1;
    }
    std::fwrite(dot.data(), 1, dot.size(), pipe);
    const int status = pclose(pipe);
    if (status != 0) {
      std::cerr << "framegraph frames: graphviz dot failed (status " << status << ") writing " << png_file_ << '\n';
      return 1;
    }
  }
  return 0;
}

}  // namespace framegraph::cli
