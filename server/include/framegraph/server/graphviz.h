#pragma once

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>
#include <string_view>
#include <variant>

namespace framegraph::server {

/// `s` as a Graphviz quoted string (double quotes, with `"` and `\` escaped).
std::string DotQuote(std::string_view s);

/// How Graphviz's dot is run.
struct DotOptions {
  /// The program: a path, or a name looked up on PATH.
  std::string command = "dot";
  /// Killed (with anything it started) after this long.
  std::chrono::milliseconds timeout{2000};
  /// Killed if its SVG grows past this.
  std::size_t max_output_bytes = std::size_t{8} << 20;
};

/// Why no SVG came out.
struct RenderError {
  enum class Kind {
    kUnavailable,  ///< dot is not installed (or not executable)
    kTimeout,      ///< it ran longer than DotOptions::timeout
    kFailed,       ///< it exited non-zero, was killed, or printed no SVG
    kTooLarge,     ///< its output passed DotOptions::max_output_bytes
  };
  Kind kind = Kind::kFailed;
  std::string message;
};

/// SVG text (from its `<svg` element on, without the XML prolog) or why not.
using SvgOrError = std::variant<std::string, RenderError>;

/// Runs `dot -Tsvg` on `dot_text` as a child process, bounded in time and output size. The child
/// gets the text through an in-memory file (memfd) as stdin, so no pipe is ever written and a
/// child that exits early cannot raise SIGPIPE; it runs in a process group of its own, with no
/// inherited descriptors beyond stdio and no blocked signals, and whatever happens it is reaped
/// before this returns (killed with its group on a timeout or an oversize output), so neither a
/// missing nor a slow nor a runaway dot can hang the caller or leave a process behind.
/// Thread-safe (posix_spawn: safe in a multithreaded process).
SvgOrError RunDot(const std::string& dot_text, const DotOptions& options);

/// RunDot behind a cache: the same text is rendered once (a failure is retried after
/// `retry_after`), and renders are serialised, so however many clients poll the status page, at
/// most one dot runs at a time and only when the drawing changed.
///
/// Thread-safety: any thread. Non-copyable.
class SvgRenderer {
 public:
  explicit SvgRenderer(DotOptions options, std::chrono::milliseconds retry_after = std::chrono::seconds(10));
  SvgRenderer(const SvgRenderer&) = delete;
  SvgRenderer& operator=(const SvgRenderer&) = delete;

  SvgOrError Render(const std::string& dot_text);
  /// How many times dot was started.
  std::size_t runs() const;

 private:
  using Clock = std::chrono::steady_clock;
  const DotOptions options_;
  const std::chrono::milliseconds retry_after_;
  mutable std::mutex mutex_;  // held while dot runs: renders are serialised
  std::string last_text_;
  SvgOrError last_ = RenderError{RenderError::Kind::kFailed, "nothing rendered yet"};
  Clock::time_point last_at_{};
  bool have_last_ = false;
  std::size_t runs_ = 0;
};

}  // namespace framegraph::server
