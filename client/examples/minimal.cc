// A minimal framegraph client: publish one static and one dynamic transform, then look one up.
//   framegraphd --domain 7 &   and then   build/bin/framegraph-example-minimal --domain 7
#include <cstdio>
#include <cstdlib>
#include <string>

#include "framegraph/client/client.h"

int main(int argc, char** argv) {
  framegraph::client::ClientOptions options;
  if (argc == 3 && std::string(argv[1]) == "--domain") options.domain_id = std::atoi(argv[2]);
  framegraph::client::Client client(options);
  if (auto s = client.Ping(std::chrono::seconds(5)); !s) {
    // The message says what was found (no server, or a silent one) and names the likely causes.
    std::fprintf(stderr, "no framegraphd answered within 5 s: %s\n", s.error().message.c_str());
    return 1;
  }
  using framegraph::core::RigidTransform;
  using framegraph::core::Rotation;
  // Frames: M map, B base_link, C camera.
  const RigidTransform X_BC(Rotation(), Eigen::Vector3d(0.1, 0, 0.3));
  const auto now = std::chrono::time_point_cast<framegraph::core::Duration>(std::chrono::system_clock::now());
  const RigidTransform X_MB(*Rotation::FromRollPitchYaw(0, 0, 1.57), Eigen::Vector3d(2, 1, 0));
  if (auto s = client.Set("base_link", "camera", framegraph::core::kTimeZero, X_BC, true, std::chrono::seconds(1)); !s) {
    std::fprintf(stderr, "set failed: %s\n", s.error().message.c_str());
    return 1;
  }
  if (auto s = client.Set("map", "base_link", now, X_MB, false, std::chrono::seconds(1)); !s) {
    std::fprintf(stderr, "set failed: %s\n", s.error().message.c_str());
    return 1;
  }
  auto X_MC = client.Lookup("map", "camera", framegraph::core::kTimeZero, std::chrono::seconds(1));
  if (!X_MC) {
    std::fprintf(stderr, "lookup failed: %s\n", X_MC.error().message.c_str());
    return 1;
  }
  const auto& p = X_MC->X_target_source.translation();
  const auto& q = X_MC->X_target_source.rotation().quaternion();
  std::printf("map <- camera: t = (%.3f, %.3f, %.3f), q(wxyz) = (%.4f, %.4f, %.4f, %.4f)\n", p.x(), p.y(), p.z(), q.w(),
              q.x(), q.y(), q.z());
  return 0;
}
