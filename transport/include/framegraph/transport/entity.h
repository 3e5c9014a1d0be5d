#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include <dds/dds.h>
#include <spdlog/logger.h>

namespace framegraph::transport {

/// A failed Cyclone DDS call. Carries the dds_return_t (negative) and says which call failed.
class DdsError : public std::runtime_error {
 public:
  DdsError(dds_return_t rc, std::string_view what);
  dds_return_t rc() const { return rc_; }

 private:
  dds_return_t rc_;
};

/// The one choke point for Cyclone return codes: throws DdsError when rc < 0, else returns rc
/// (entity handles are positive return codes). `what` names the call, e.g. "dds_write".
inline dds_return_t CheckDds(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw DdsError(rc, what);
  return rc;
}

/// The logger transport uses for what it cannot throw (destructors, Cyclone callbacks). main
/// injects "framegraph.transport"; until then a logger with no sinks swallows everything.
/// Thread-safe.
void SetLogger(std::shared_ptr<spdlog::logger> logger);
std::shared_ptr<spdlog::logger> Logger();

/// Owns one dds_entity_t. Move-only. The destructor calls dds_delete (which also deletes the
/// entity's children) and logs, never throws, on failure. Declare parents before children so that
/// members are destroyed children first.
class Entity {
 public:
  Entity() = default;
  /// Takes ownership of `handle`; throws DdsError when it is a (negative) error code.
  Entity(dds_entity_t handle, std::string_view what) : handle_(CheckDds(handle, what)) {}
  ~Entity() { reset(); }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = other.handle_;
      other.handle_ = 0;
    }
    return *this;
  }

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  /// Deletes the entity now (no-op when empty). noexcept; logs failures.
  void reset() noexcept;

 private:
  dds_entity_t handle_ = 0;
};

/// Owns a dds_qos_t. Move-only. Builders return *this so QoS reads as one expression.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  ~Qos() {
    if (qos_ != nullptr) dds_delete_qos(qos_);
  }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& other) noexcept : qos_(other.qos_) { other.qos_ = nullptr; }
  Qos& operator=(Qos&&) = delete;

  Qos& Reliable(dds_duration_t max_blocking = DDS_SECS(1)) {
    dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, max_blocking);
    return *this;
  }
  Qos& BestEffort() {
    dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
    return *this;
  }
  Qos& KeepLast(int32_t depth) {
    dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  Qos& KeepAll() {
    dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  Qos& Volatile() {
    dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
    return *this;
  }
  /// TRANSIENT_LOCAL plus the durability-service settings rmw_cyclonedds uses.
  Qos& TransientLocal(int32_t depth) {
    dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  /// Restricts the endpoint to classic CDR (XCDR1), as rmw_cyclonedds does.
  Qos& Xcdr1() {
    dds_data_representation_id_t rep = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos_, 1, &rep);
    return *this;
  }
  /// ROS 2's writer_data_lifecycle autodispose = false.
  Qos& NoAutodispose() {
    dds_qset_writer_data_lifecycle(qos_, false);
    return *this;
  }
  /// OWNERSHIP EXCLUSIVE (readers and writers alike; a writer's `strength` decides, readers pass 0).
  Qos& Exclusive(int32_t strength = 0) {
    dds_qset_ownership(qos_, DDS_OWNERSHIP_EXCLUSIVE);
    dds_qset_ownership_strength(qos_, strength);
    return *this;
  }
  /// LIVELINESS MANUAL_BY_TOPIC: the writer is alive while it writes or asserts liveliness
  /// (dds_assert_liveliness) at least once per `lease`; readers see it lose liveliness after that.
  Qos& ManualLiveliness(dds_duration_t lease) {
    dds_qset_liveliness(qos_, DDS_LIVELINESS_MANUAL_BY_TOPIC, lease);
    return *this;
  }
  /// One partition (for publishers and subscribers).
  Qos& Partition(const char* name) {
    dds_qset_partition1(qos_, name);
    return *this;
  }

  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// Owns a dds_listener_t. Move-only.
class Listener {
 public:
  explicit Listener(void* arg) : listener_(dds_create_listener(arg)) {}
  ~Listener() {
    if (listener_ != nullptr) dds_delete_listener(listener_);
  }
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  dds_listener_t* get() const { return listener_; }

 private:
  dds_listener_t* listener_;
};

}  // namespace framegraph::transport
