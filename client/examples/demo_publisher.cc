// framegraph-demo-publisher: a robot driving a circle. Publishes map→odom (slow drift correction),
// odom→base_link (circle of radius 2 m, one lap per 20 s) at 50 Hz on framegraph/tf, and the
// static sensor mounts base_link→{laser,camera} once on framegraph/tf_static (TRANSIENT_LOCAL,
// so a server started later still gets them). Stops on SIGINT/SIGTERM or after --duration s.
//   framegraph-demo-publisher [--domain N] [--rate HZ] [--duration S]
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <thread>

#include "framegraph/client/client.h"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  framegraph::ClientOptions options;
  double rate_hz = 50;
  double duration_s = 0;  // 0 = until a signal
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--domain") {
      options.domain_id = std::atoi(argv[i + 1]);
    } else if (a == "--rate") {
      rate_hz = std::atof(argv[i + 1]);
    } else if (a == "--duration") {
      duration_s = std::atof(argv[i + 1]);
    } else {
      std::fprintf(stderr, "usage: %s [--domain N] [--rate HZ] [--duration S]\n", argv[0]);
      return 2;
    }
  }
  if (!(rate_hz > 0 && rate_hz <= 1000)) {
    std::fputs("--rate must be in (0, 1000]\n", stderr);
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  using framegraph::core::RigidTransform;
  using framegraph::core::Rotation;
  framegraph::Client client(options);
  framegraph::StaticBroadcaster statics(client, "demo_publisher");
  framegraph::Broadcaster tf(client, "demo_publisher");
  // Frames: M map, O odom, B base_link, L laser, C camera.
  statics.SendTransforms({
      framegraph::MakeSet("base_link", "laser", framegraph::core::kTimeZero,
                          RigidTransform(Rotation(), Eigen::Vector3d(0.2, 0, 0.3)), true),
      framegraph::MakeSet("base_link", "camera", framegraph::core::kTimeZero,
                          RigidTransform(*Rotation::FromRollPitchYaw(-std::numbers::pi / 2, 0, -std::numbers::pi / 2),
                                         Eigen::Vector3d(0.25, 0, 0.5)),
                          true),
  });
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  std::printf("demo publisher: map->odom->base_link->{laser,camera} at %.0f Hz on domain %d\n", rate_hz,
              options.domain_id);
  std::fflush(stdout);
  while (g_stop == 0) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (duration_s > 0 && t >= duration_s) break;
    const auto stamp = std::chrono::time_point_cast<framegraph::core::Duration>(std::chrono::system_clock::now());
    const double w = 2 * std::numbers::pi / 20.0;  // one lap per 20 s
    const double theta = w * t;
    const RigidTransform X_MO(*Rotation::FromRollPitchYaw(0, 0, 0.01 * std::sin(0.1 * t)),
                              Eigen::Vector3d(0.05 * std::sin(0.05 * t), 0, 0));
    const RigidTransform X_OB(*Rotation::FromRollPitchYaw(0, 0, theta + std::numbers::pi / 2),
                              Eigen::Vector3d(2 * std::cos(theta), 2 * std::sin(theta), 0));
    try {
      tf.SendTransforms({framegraph::MakeSet("map", "odom", stamp, X_MO, false),
                         framegraph::MakeSet("odom", "base_link", stamp, X_OB, false)});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "publish failed: %s\n", e.what());
      return 1;
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  return 0;
}
