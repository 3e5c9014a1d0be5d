#include "framegraph/transport/entity.h"

#include <atomic>
#include <mutex>
#include <string>

namespace framegraph::transport {
namespace {

std::mutex& LoggerMutex() {
  static std::mutex m;
  return m;
}
std::shared_ptr<spdlog::logger>& LoggerSlot() {
  // A logger with no sinks until main injects one: library code never calls spdlog::get().
  static auto logger = std::make_shared<spdlog::logger>("framegraph.transport");
  return logger;
}

std::string Describe(dds_return_t rc, std::string_view what) {
  std::string text(what);
  text += " failed: ";
  text += dds_strretcode(rc);
  text += " (";
  text += std::to_string(rc);
  text += ")";
  return text;
}

}  // namespace

DdsError::DdsError(dds_return_t rc, std::string_view what) : std::runtime_error(Describe(rc, what)), rc_(rc) {}

void SetLogger(std::shared_ptr<spdlog::logger> logger) {
  if (!logger) return;
  std::lock_guard lock(LoggerMutex());
  LoggerSlot() = std::move(logger);
}

std::shared_ptr<spdlog::logger> Logger() {
  std::lock_guard lock(LoggerMutex());
  return LoggerSlot();
}

void Entity::reset() noexcept {
  if (handle_ <= 0) return;
  const dds_return_t rc = dds_delete(handle_);
  // Deleting a parent deletes its children: a child whose parent went first reports
  // ALREADY_DELETED / BAD_PARAMETER, which is harmless.
  if (rc < 0 && rc != DDS_RETCODE_ALREADY_DELETED && rc != DDS_RETCODE_BAD_PARAMETER) {
    try {
      Logger()->warn("dds_delete({}) failed: {}", handle_, dds_strretcode(rc));
    } catch (...) {  // logging never throws out of a destructor
    }
  }
  handle_ = 0;
}

}  // namespace framegraph::transport
