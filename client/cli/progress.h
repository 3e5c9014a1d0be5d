#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace framegraph::cli {

/// "recording  1234 msgs  0.12 MB  0:00:07" (+ "  " + extra when given): one progress line.
std::string FormatProgress(std::string_view label, std::uint64_t messages, std::uint64_t bytes,
                           std::chrono::steady_clock::duration elapsed, std::string_view extra = {});

/// A progress line on stderr for long-running commands (record, replay), redrawn in place at
/// most four times a second, and only when stderr is a terminal: piped or redirected, it prints
/// nothing, so logs and scripts see only the commands' final summary lines.
/// Not thread-safe (one command's loop owns it).
class Progress {
 public:
  explicit Progress(std::string label);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { Finish(); }

  void Update(std::uint64_t messages, std::uint64_t bytes, std::string_view extra = {});
  /// Draws the last state and ends the line (when anything was drawn). Idempotent.
  void Finish();
  bool enabled() const { return enabled_; }

 private:
  void Draw(std::uint64_t messages, std::uint64_t bytes, std::string_view extra);

  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_draw_{};
  std::uint64_t messages_ = 0;
  std::uint64_t bytes_ = 0;
  std::string extra_;
  std::size_t last_width_ = 0;
};

}  // namespace framegraph::cli
