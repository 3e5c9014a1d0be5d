#include "progress.h"

#include <unistd.h>

namespace framegraph::cli {

std::string FormatProgress(std::string_view label, std::uint64_t messages, std::uint64_t bytes,
                           std::chrono::steady_clock::duration elapsed, std::string_view extra) {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(elapsed).count();
  char text[160];
  std::snprintf(text, sizeof text, "%.*s  %llu msgs  %.2f MB  %lld:%02lld:%02lld", static_cast<int>(label.size()),
                label.data(), static_cast<unsigned long long>(messages), static_cast<double>(bytes) / 1e6,
                static_cast<long long>(s / 3600), static_cast<long long>(s / 60 % 60), static_cast<long long>(s % 60));
  std::string out = text;
  if (!extra.empty()) out.append("  ").append(extra);
  return out;
}

Progress::Progress(std::string label) : label_(std::move(label)), enabled_(::isatty(STDERR_FILENO) == 1) {}

void Progress::Update(std::uint64_t messages, std::uint64_t bytes, std::string_view extra) {
  messages_ = messages;
  bytes_ = bytes;
  extra_ = extra;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(250)) return;
  last_draw_ = now;
  Draw(messages, bytes, extra);
}

void Progress::Draw(std::uint64_t messages, std::uint64_t bytes, std::string_view extra) {
  const std::string line = FormatProgress(label_, messages, bytes, std::chrono::steady_clock::now() - start_, extra);
  // Carriage return, the line, and blanks over whatever a longer previous line left.
  const std::size_t pad = last_width_ > line.size() ? last_width_ - line.size() : 0;
  std::fprintf(stderr, "\r%s%*s", line.c_str(), static_cast<int>(pad), "");
  std::fflush(stderr);
  last_width_ = line.size();
  drawn_ = true;
}

void Progress::Finish() {
  if (!enabled_ || !drawn_) return;
  Draw(messages_, bytes_, extra_);
  std::fputc('\n', stderr);
  std::fflush(stderr);
  drawn_ = false;
  enabled_ = false;
}

}  // namespace framegraph::cli
