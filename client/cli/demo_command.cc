#include "demo_command.h"

#include <cmath>
#include <iostream>
#include <numbers>
#include <thread>

#include "framegraph/client/broadcaster.h"

namespace framegraph::cli {
namespace {

// Frames: M map, O odom, B base_link, L laser, C camera.
core::RigidTransform Pose(double x, double y, double z, double roll, double pitch, double yaw) {
  return core::RigidTransform(*core::Rotation::FromRollPitchYaw(roll, pitch, yaw), Eigen::Vector3d(x, y, z));
}

}  // namespace

CLI::App* DemoCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "demo",
      "Publish a demo robot driving a circle: map->odom (static), odom->base_link (dynamic), "
      "base_link->{laser,camera} (static sensor mounts).");
  app->add_option("--rate", rate_hz_, "odom->base_link samples per second")->capture_default_str()->check(
      CLI::Range(0.1, 1000.0));
  app->add_option("--radius", radius_m_, "Circle radius, meters")->capture_default_str()->check(
      CLI::Range(0.01, 1000.0));
  app->add_option("--speed", speed_mps_, "Forward speed, m/s")->capture_default_str()->check(CLI::Range(0.0, 100.0));
  app->add_option("--duration", duration_s_, "Stop after S seconds (0 = until Ctrl-C)")->check(CLI::NonNegativeNumber);
  flags_.Add(app, "Unused by demo (it publishes whether or not a server listens)");
  return app;
}

int DemoCommand::Run() {
  InstallStopHandler();
  std::unique_ptr<client::Client> client = MakeClient(flags_, "demo");
  if (client == nullptr) return 1;
  try {
    client::StaticBroadcaster statics(*client, "framegraph demo");
    client::Broadcaster dynamic(*client, "framegraph demo");
    const double pi = std::numbers::pi;
    const core::TimePoint now = Now();
    statics.SendTransforms({
        client::MakeSet("map", "odom", now, Pose(0.5, -0.25, 0, 0, 0, 0.05), true),
        client::MakeSet("base_link", "laser", now, Pose(0.20, 0, 0.15, 0, 0, 0), true),
        // Camera looking forward and slightly down (pitch +10°: z axis tilts toward the floor).
        client::MakeSet("base_link", "camera", now, Pose(0.25, 0, 0.30, 0, 10 * pi / 180, 0), true),
    });
    std::cerr << "framegraph demo: map->odom, base_link->laser, base_link->camera static; odom->base_link at "
              << rate_hz_ << " Hz on a circle of radius " << radius_m_ << " m (domain " << flags_.domain << ")\n";
    const double omega = speed_mps_ / radius_m_;  // rad/s around the circle
    const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz_));
    const auto start = std::chrono::steady_clock::now();
    const auto end = duration_s_ > 0 ? start + std::chrono::nanoseconds(static_cast<std::int64_t>(duration_s_ * 1e9))
                                     : std::chrono::steady_clock::time_point::max();
    auto next = start;
    std::uint64_t sent = 0;
    while (!StopRequested() && std::chrono::steady_clock::now() < end) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double angle = omega * t;
      // Counter-clockwise around the odom origin, heading along the tangent.
      dynamic.SendTransform("odom", "base_link", Now(),
                            Pose(radius_m_ * std::cos(angle), radius_m_ * std::sin(angle), 0, 0, 0, angle + pi / 2));
      ++sent;
      next += period;
      if (!SleepUntil(std::min(next, end))) break;
    }
    std::cerr << "framegraph demo: stopped after " << sent << " samples\n";
  } catch (const std::exception& e) {
    std::cerr << "framegraph demo: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
