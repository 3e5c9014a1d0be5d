// Rotation benchmarks of framegraph-bench (its main is in framegraph_bench.cc): the cost of one
// Rotation::Slerp between two of 64 random rotations, the interpolation every lookup between two
// stamps does. (It was a "rough cost" printout in the unit tests, which asserted nothing.)
#include <cstddef>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "framegraph/core/rotation.h"

namespace {

using framegraph::core::Rotation;

std::vector<Rotation> RandomRotations(int n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal;
  std::vector<Rotation> rs;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d axis;
    do {
      axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    } while (axis.norm() < 1e-3);
    rs.push_back(*Rotation::FromAxisAngle(axis.normalized(), 1.0 + 0.01 * i));
  }
  return rs;
}

void BM_Rotation_Slerp(benchmark::State& state) {
  const std::vector<Rotation> rs = RandomRotations(64);
  std::size_t n = 0;
  for (auto _ : state) {
    const Rotation r = Rotation::Slerp(rs[n & 63], rs[(n + 17) & 63], 0.37);
    benchmark::DoNotOptimize(r);
    ++n;
  }
}
BENCHMARK(BM_Rotation_Slerp);

}  // namespace
