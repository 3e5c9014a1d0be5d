#include "lookup_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>
#include <optional>

#include "framegraph/core/format.h"
#include "framegraph/core/time.h"

namespace framegraph::cli {
namespace {

/// How often `lookup --via shm` retries the segment for its first answer (the server may still be
/// starting, or the frames not yet set).
constexpr std::chrono::milliseconds kShmFirstAnswerPoll{20};

/// --time / --source-time as a TimePoint, or nullopt after a usage message naming the flag. Only
/// seconds the DDS wire carries are accepted: finite, not negative, below 2^31 (int32 seconds).
/// (CLI11's NonNegativeNumber, used before, let NaN through, since NaN < 0 is false, and FromSeconds
/// of NaN is undefined: the server then reported "got −633437444.85 s".)
std::optional<core::TimePoint> TimeFlag(const char* flag, double seconds) {
  if (std::isfinite(seconds) && seconds >= 0 && seconds <= core::kMaxSeconds) {
    const core::TimePoint t = core::FromSeconds(seconds);
    if (core::ValidateWireTime(t, flag).ok()) return t;
  }
  std::cerr << "framegraph lookup: " << flag << " must be a finite number of seconds in [0, " << core::kWireSecondsEnd
            << ") (the DDS wire carries int32 seconds), got " << core::FormatNumber(seconds) << '\n';
  return std::nullopt;
}

std::string Row(const Eigen::Matrix4d& M, int row) {
  std::string text = "    [";
  for (int col = 0; col < 4; ++col) {
    std::string cell = Fixed(M(row, col), 6);
    text += std::string(cell.size() < 10 ? 10 - cell.size() : 0, ' ') + cell;
  }
  return text + " ]";
}

}  // namespace

void PrintPose(const std::string& target, const std::string& source, const core::StampedTransform& X,
               core::TimePoint now, std::ostream& out) {
  const core::RigidTransform& X_TS = X.X_target_source;
  const Eigen::Vector3d& p = X_TS.translation();
  const Eigen::Quaterniond& q = X_TS.rotation().quaternion();
  const core::RollPitchYaw rpy = X_TS.rotation().ToRollPitchYaw();
  constexpr double kDeg = 180.0 / std::numbers::pi;
  out << "pose of " << source << " in " << target << " (maps points in " << source << " to " << target
      << ": p_" << target << " = X * p_" << source << ")\n";
  // A chain of static transforms only has no stamp (tf2 returns time 0): it holds at all times, so
  // an "age" would be the time since 1970.
  if (X.stamp == core::kTimeZero) {
    out << "  at time 0  (static transforms only: valid at all times)\n";
  } else {
    out << "  at time " << StampText(X.stamp) << "  (age " << Fixed(core::ToSeconds(now - X.stamp), 3) << " s)\n";
  }
  out << "  translation [m]      x " << Fixed(p.x(), 6) << "  y " << Fixed(p.y(), 6) << "  z " << Fixed(p.z(), 6)
      << '\n';
  out << "  quaternion (w x y z) " << Fixed(q.w(), 6) << ' ' << Fixed(q.x(), 6) << ' ' << Fixed(q.y(), 6) << ' '
      << Fixed(q.z(), 6) << '\n';
  out << "  RPY [rad]            roll " << Fixed(rpy.roll_rad, 6) << "  pitch " << Fixed(rpy.pitch_rad, 6) << "  yaw "
      << Fixed(rpy.yaw_rad, 6) << (rpy.gimbal_lock ? "  (gimbal lock: roll set to 0)" : "") << '\n';
  out << "  RPY [deg]            roll " << Fixed(rpy.roll_rad * kDeg, 4) << "  pitch " << Fixed(rpy.pitch_rad * kDeg, 4)
      << "  yaw " << Fixed(rpy.yaw_rad * kDeg, 4) << "   (R = Rz(yaw)·Ry(pitch)·Rx(roll))\n";
  const Eigen::Matrix4d M = X_TS.ToMatrix4();
  out << "  matrix 4x4 (X_" << target << "_" << source << ")\n";
  for (int row = 0; row < 4; ++row) out << Row(M, row) << '\n';
}

CLI::App* LookupCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "lookup",
      "Print the pose of SOURCE in TARGET (X_TARGET_SOURCE, which maps points in SOURCE to TARGET), once or "
      "--watch, like tf2_echo but with the direction spelled out.");
  app->add_option("TARGET", target_, "Frame the pose is expressed in (tf2's target_frame)")->required();
  app->add_option("SOURCE", source_, "Frame whose pose is printed (tf2's source_frame)")->required();
  app->add_flag("--watch", watch_, "Keep printing at --rate until Ctrl-C, --count or --duration");
  app->add_option("--rate", rate_hz_, "With --watch: lookups per second")->capture_default_str()->check(
      CLI::Range(0.001, 1000.0));
  app->add_option("--count", count_, "With --watch: stop after N prints (0 = no limit)")->check(CLI::NonNegativeNumber);
  app->add_option("--duration", duration_s_, "With --watch: stop after S seconds (0 = no limit)")
      ->check(CLI::NonNegativeNumber);
  // Checked in Run() (TimeFlag), with one message for every value the wire cannot carry.
  app->add_option("--time", time_s_,
                  "Stamp to look up, seconds since the epoch, below 2^31 (0 = latest common time)");
  app->add_option("--source-time", source_time_s_,
                  "Time travel: SOURCE at this time (0 = latest), TARGET at --time, through --fixed");
  app->add_option("--fixed", fixed_, "Time travel: the frame assumed not to move between the two times");
  app->add_option("--mcap", mcap_, "Answer offline from this MCAP recording instead of the service (no --watch)");
  flags_.Add(app, "Seconds to wait for the service and for the frames to become connected");
  flags_.AddVia(app);
  app->footer(
      "Examples:\n"
      "  framegraph lookup map camera                # once: camera's pose in map\n"
      "  framegraph lookup map camera --watch --rate 10\n"
      "  framegraph lookup odom base_link --time 1765680000.5 --source-time 1765680001 --fixed map\n"
      "Exit status: 0 when printed (for --watch: when stopped), 1 if the service or the frames did not answer "
      "within --timeout, 2 on usage errors.");
  return app;
}

int LookupCommand::Run() {
  const bool time_travel = !fixed_.empty();
  if (!time_travel && source_time_s_ != 0) {
    std::cerr << "framegraph lookup: --source-time needs --fixed (the frame assumed not to move)\n";
    return 2;
  }
  const std::optional<core::TimePoint> time = TimeFlag("--time", time_s_);
  const std::optional<core::TimePoint> source_time = TimeFlag("--source-time", source_time_s_);
  if (!time || !source_time) return 2;
  if (!mcap_.empty()) return RunFromRecording(*time, *source_time);
  InstallStopHandler();
  std::unique_ptr<client::Client> client = ConnectToServer(flags_, "lookup");
  if (client == nullptr) return 1;
  auto lookup = [&](core::Duration timeout) {
    return time_travel ? client->Lookup(target_, *time, source_, *source_time, fixed_, timeout)
                       : client->Lookup(target_, source_, *time, timeout);
  };

  // First answer: wait on the server until the frames are connected (no polling here), then the
  // real lookup (for time travel the wait only covers connectivity). wait_for_transform is a DDS
  // call, so with --via shm, whose answers must come from the segment alone, the first answer is
  // polled from the segment instead, until --timeout.
  client::Client::StampedResult first = core::Error{core::ErrorCode::kTimeout, "no lookup made", {}};
  if (flags_.via == "shm") {
    const auto deadline = std::chrono::steady_clock::now() + flags_.timeout();
    while (!(first = lookup(flags_.timeout())) && std::chrono::steady_clock::now() < deadline &&
           SleepUntil(std::min(deadline, std::chrono::steady_clock::now() + kShmFirstAnswerPoll))) {
    }
  } else {
    first = time_travel ? client->WaitForTransform(target_, source_, core::kTimeZero, flags_.timeout())
                        : client->WaitForTransform(target_, source_, *time, flags_.timeout());
    if (first && time_travel) first = lookup(flags_.timeout());
  }
  if (!first) {
    std::cerr << "framegraph lookup: " << target_ << " <- " << source_ << ": " << core::ToString(first.error().code)
              << ": " << first.error().message << '\n';
    return 1;
  }
  PrintPose(target_, source_, *first, Now(), std::cout);
  std::cout << std::flush;
  if (!watch_) return 0;

  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz_));
  const auto start = std::chrono::steady_clock::now();
  const auto end = duration_s_ > 0 ? start + std::chrono::nanoseconds(static_cast<std::int64_t>(duration_s_ * 1e9))
                                   : std::chrono::steady_clock::time_point::max();
  long printed = 1;
  auto next = start + period;
  while ((count_ == 0 || printed < count_) && SleepUntil(std::min(next, end)) && std::chrono::steady_clock::now() < end) {
    next += period;
    const client::Client::StampedResult r = lookup(flags_.timeout());
    std::cout << '\n';
    if (r) {
      PrintPose(target_, source_, *r, Now(), std::cout);
    } else {
      // Like tf2_echo: a failure in watch mode is reported and the watch goes on.
      std::cout << "lookup failed: " << core::ToString(r.error().code) << ": " << r.error().message << '\n';
    }
    std::cout << std::flush;
    ++printed;
  }
  return 0;
}

}  // namespace framegraph::cli
