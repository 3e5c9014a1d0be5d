#include "publish_command.h"

#include <cmath>
#include <iostream>
#include <numbers>
#include <thread>

#include "framegraph/client/broadcaster.h"

namespace framegraph::cli {

core::Result<core::RigidTransform> BuildTransform(const PublishFlags& f) {
  if (f.parent.empty()) return core::InvalidArgument("--parent is required (the frame the pose is expressed in)");
  if (f.child.empty()) return core::InvalidArgument("--child is required (the frame being placed)");
  if (f.parent == f.child) return core::InvalidArgument("--parent and --child must differ, both are \"" + f.parent + "\"");
  const bool euler = f.roll || f.pitch || f.yaw;
  const int quaternion_count = (f.qw ? 1 : 0) + (f.qx ? 1 : 0) + (f.qy ? 1 : 0) + (f.qz ? 1 : 0);
  if (euler && quaternion_count > 0) {
    return core::InvalidArgument("cannot give both --roll/--pitch/--yaw and --qw/--qx/--qy/--qz rotations");
  }
  if (quaternion_count > 0 && quaternion_count < 4) {
    return core::InvalidArgument("a quaternion needs all four of --qw --qx --qy --qz");
  }
  if (f.degrees && !euler) return core::InvalidArgument("--degrees applies to --roll/--pitch/--yaw only");
  const Eigen::Vector3d p_PoCo_P(f.x, f.y, f.z);
  if (!p_PoCo_P.allFinite()) return core::InvalidArgument("--x, --y and --z must be finite");
  core::Result<core::Rotation> R_PC = core::Rotation();
  if (euler) {
    const double unit = f.degrees ? std::numbers::pi / 180.0 : 1.0;
    R_PC = core::Rotation::FromRollPitchYaw(f.roll.value_or(0) * unit, f.pitch.value_or(0) * unit,
                                            f.yaw.value_or(0) * unit);
  } else if (quaternion_count == 4) {
    R_PC = core::Rotation::FromQuaternion(*f.qw, *f.qx, *f.qy, *f.qz);
  }
  if (!R_PC) return R_PC.error();
  return core::RigidTransform::Make(*R_PC, p_PoCo_P);
}

CLI::App* PublishCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "publish",
      "Publish one transform X_PARENT_CHILD (CHILD's pose in PARENT): dynamic at --rate on framegraph/tf, or "
      "--static on framegraph/tf_static (TRANSIENT_LOCAL, so a server started later still gets it).");
  app->add_option("--parent", pose_.parent, "Parent frame (the pose is expressed in it)");
  app->add_option("--child", pose_.child, "Child frame (the frame being placed)");
  app->add_option("--x", pose_.x, "Translation x of CHILD's origin in PARENT, meters");
  app->add_option("--y", pose_.y, "Translation y, meters");
  app->add_option("--z", pose_.z, "Translation z, meters");
  app->add_option("--roll", pose_.roll, "Rotation about x (radians, or degrees with --degrees)");
  app->add_option("--pitch", pose_.pitch, "Rotation about y");
  app->add_option("--yaw", pose_.yaw, "Rotation about z; R = Rz(yaw)·Ry(pitch)·Rx(roll)");
  app->add_flag("--degrees", pose_.degrees, "--roll/--pitch/--yaw are in degrees");
  app->add_option("--qw", pose_.qw, "Quaternion w (give all four of --qw --qx --qy --qz; normalised)");
  app->add_option("--qx", pose_.qx, "Quaternion x");
  app->add_option("--qy", pose_.qy, "Quaternion y");
  app->add_option("--qz", pose_.qz, "Quaternion z");
  app->add_flag("--static", static_, "Publish once as a static transform and keep it available until stopped");
  app->add_option("--rate", rate_hz_, "Dynamic: samples per second, each stamped with the current time")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 10000.0));
  app->add_option("--count", count_, "Dynamic: stop after N samples (0 = no limit)")->check(CLI::NonNegativeNumber);
  app->add_option("--duration", duration_s_, "Stop after S seconds (0 = until Ctrl-C)")->check(CLI::NonNegativeNumber);
  flags_.Add(app, "Seconds to wait for a subscriber (the service) before the first dynamic sample");
  app->footer(
      "No rotation flags means identity. Positional arguments are not accepted (tf2's static_transform_publisher\n"
      "order x y z yaw pitch roll has confused people for years).\n"
      "Examples:\n"
      "  framegraph publish --static --parent base_link --child laser --x 0.2 --z 0.15 --yaw 90 --degrees\n"
      "  framegraph publish --parent odom --child base_link --x 1 --qw 1 --qx 0 --qy 0 --qz 0 --rate 50 "
      "--duration 10");
  return app;
}

int PublishCommand::Run() {
  const core::Result<core::RigidTransform> X_PC = BuildTransform(pose_);
  if (!X_PC) {
    std::cerr << "framegraph publish: " << X_PC.error().message << '\n';
    return 2;
  }
  if (static_ && count_ != 0) {
    std::cerr << "framegraph publish: --count applies to dynamic publishing only (a static transform is sent once)\n";
    return 2;
  }
  InstallStopHandler();
  std::unique_ptr<client::Client> client = MakeClient(flags_, "publish");
  if (client == nullptr) return 1;
  const auto start = std::chrono::steady_clock::now();
  const auto end = duration_s_ > 0 ? start + std::chrono::nanoseconds(static_cast<std::int64_t>(duration_s_ * 1e9))
                                   : std::chrono::steady_clock::time_point::max();
  try {
    if (static_) {
      client::StaticBroadcaster broadcaster(*client, "framegraph publish");
      broadcaster.SendTransform(pose_.parent, pose_.child, *X_PC);
      std::cerr << "framegraph publish: static " << pose_.parent << " -> " << pose_.child
                << " sent; kept available until " << (duration_s_ > 0 ? "--duration ends" : "Ctrl-C") << '\n';
      SleepUntil(end);
      return 0;
    }
    client::Broadcaster broadcaster(*client, "framegraph publish");
    // Give discovery a moment so the first samples are not sent into the void (bounded).
    const auto match_deadline = std::min(end, start + flags_.timeout());
    while (!broadcaster.Matched() && std::chrono::steady_clock::now() < match_deadline && !StopRequested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz_));
    auto next = std::chrono::steady_clock::now();
    long sent = 0;
    while ((count_ == 0 || sent < count_) && !StopRequested() && std::chrono::steady_clock::now() < end) {
      broadcaster.SendTransform(pose_.parent, pose_.child, Now(), *X_PC);
      ++sent;
      next += period;
      if (count_ != 0 && sent >= count_) break;
      if (!SleepUntil(std::min(next, end))) break;
    }
    // RELIABLE delivery of the last samples needs the writer alive a little longer.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::cerr << "framegraph publish: sent " << sent << " samples of " << pose_.parent << " -> " << pose_.child << '\n';
  } catch (const std::exception& e) {
    std::cerr << "framegraph publish: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
