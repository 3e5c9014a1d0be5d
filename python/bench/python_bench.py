"""Figures of the Python module (docs/python.md, "Figures"), each side by side in one run.

  lookup:   Python Client.lookup p50 over DDS against the C++ client on the same framegraphd. The
            figure interleaves, in each round, chunks of Python calls with chunks of the same lookups
            made from C++ through the same client (Client._time_cpp_lookups, without the GIL), so
            both see the same process, participant and moment and the ratio is the binding's cost.
            For reference each round also runs framegraph-service-bench, a separate C++ process,
            before the Python chunks (a sequential comparison, which the machine's drift between
            the two phases moves by +-30 % on a shared 2-core VM).
  convert:  100,000 local conversions through framegraph.convert against scipy's batch conversion.

Usage (from the repository, after building):
  tests/testing/with_test_domain.sh env PYTHONPATH=build/python /usr/bin/python3 \
      python/bench/python_bench.py --bin build/bin --domain @DOMAIN@ [--requests 5000] [--rounds 3]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import time

import numpy as np


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def python_lookups(client, n):
    us = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        client.lookup("world", "base")
        us.append((time.perf_counter_ns() - t0) / 1e3)
    return us


def cpp_lookup_p50(bin_dir, domain, n, spin_us, env):
    out = subprocess.run([os.path.join(bin_dir, "framegraph-service-bench"), "--domain", str(domain), "--requests",
                          str(n), "--fresh", "1", "--spin-us", str(spin_us)], capture_output=True, text=True, timeout=600, env=env)
    # (Its exit status also counts the errors of its later phases; only the first phase, sequential
    # lookups at the latest time, is compared here, and the Python side checks its own replies.)
    m = re.search(r"lookup \(sync\)\s+n=\d+ p50=([0-9.]+) p90=([0-9.]+) p99=([0-9.]+)", out.stdout)
    if not m:
        raise RuntimeError("no lookup line in: " + out.stdout + out.stderr)
    return float(m.group(1)), float(m.group(3))


def lookup_figure(args):
    import framegraph
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI", None)
    server = subprocess.Popen(["timeout", "900", os.path.join(args.bin, "framegraphd"), "--domain", str(args.domain),
                               "--no-ros2", "--log-level", "warn"], env=env)
    try:
        client = framegraph.Client(args.domain, spin_us=args.spin_us)
        if not client.wait_for_server(20):
            raise RuntimeError("framegraphd did not answer")
        # The chain framegraph-service-bench sets up (it sets it again itself): world→odom static,
        # odom→base dynamic.
        client.set("world", "odom", [1, 0, 0], [1, 0, 0, 0], static=True)
        for i in range(100):
            client.set("odom", "base", [i * 0.01, 0, 0], [1, 0, 0, 0], stamp=1 + i * 0.01)
        python_lookups(client, 1000)  # warm-up
        rows = []
        chunks = 6
        per_chunk = max(1, args.requests // chunks)
        for r in range(args.rounds):
            proc50, _ = cpp_lookup_p50(args.bin, args.domain, args.requests, args.spin_us, env)
            cpp_us, py_us = [], []
            for _ in range(chunks):
                cpp_us += client._time_cpp_lookups("world", "base", per_chunk)
                py_us += python_lookups(client, per_chunk)
            cpp50, cpp99 = percentile(cpp_us, 0.5), percentile(cpp_us, 0.99)
            py50, py99 = percentile(py_us, 0.5), percentile(py_us, 0.99)
            rows.append((cpp50, py50, proc50))
            print(f"round {r + 1}: C++ client (same process, interleaved) p50 {cpp50:.1f} us p99 {cpp99:.1f} us | "
                  f"Python p50 {py50:.1f} us p99 {py99:.1f} us | p50 ratio {py50 / cpp50:.2f}x | "
                  f"framegraph-service-bench process p50 {proc50:.1f} us ({py50 / proc50:.2f}x)", flush=True)
        ratios = [py / cpp for cpp, py, _ in rows]
        proc_ratios = [py / proc for _, py, proc in rows]
        print(f"lookup p50 Python / C++ client: median {statistics.median(ratios):.2f}x over {len(rows)} rounds "
              f"of {chunks} interleaved chunks of {per_chunk} lookups each (spin {args.spin_us} us); "
              f"against the separate C++ process run before each round: median {statistics.median(proc_ratios):.2f}x")
        del client
    finally:
        server.terminate()
        server.wait(20)


def convert_figure(args):
    import framegraph
    from scipy.spatial.transform import Rotation
    n = 100_000
    rng = np.random.default_rng(1)
    q_wxyz = rng.normal(size=(n, 4))
    q_xyzw = q_wxyz[:, [1, 2, 3, 0]]
    m = Rotation.from_quat(q_xyzw).as_matrix()

    def best(f, repeat=7):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            f()
            times.append(time.perf_counter() - t0)
        return statistics.median(times) * 1e3

    cases = [
        ("quaternion -> matrix", lambda: framegraph.convert(q_wxyz, "quaternion", "matrix"),
         lambda: Rotation.from_quat(q_xyzw).as_matrix()),
        ("matrix -> quaternion", lambda: framegraph.convert(m, "matrix", "quaternion"),
         lambda: Rotation.from_matrix(m).as_quat()),
        ("quaternion -> euler ZYX", lambda: framegraph.convert(q_wxyz, "quaternion", "euler", to_sequence="ZYX"),
         lambda: Rotation.from_quat(q_xyzw).as_euler("ZYX")),
        ("quaternion -> rotation_vector", lambda: framegraph.convert(q_wxyz, "quaternion", "rotation_vector"),
         lambda: Rotation.from_quat(q_xyzw).as_rotvec()),
    ]
    import scipy
    print(f"{n} conversions, median of 7 (scipy {scipy.__version__}, numpy {np.__version__})")
    for name, ours, theirs in cases:
        a, b = best(ours), best(theirs)
        print(f"  {name:30s} framegraph {a:7.1f} ms  scipy {b:7.1f} ms  framegraph/scipy {a / b:.2f}x")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default="build/bin")
    parser.add_argument("--domain", type=int, default=None)
    parser.add_argument("--requests", type=int, default=5000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--spin-us", type=int, default=100, help="both clients' spin budget (ClientOptions::spin)")
    parser.add_argument("figures", nargs="*", default=["convert", "lookup"])
    args = parser.parse_args()
    if "convert" in args.figures:
        convert_figure(args)
    if "lookup" in args.figures:
        if args.domain is None:
            sys.exit("--domain is needed for the lookup figure (tests/testing/with_test_domain.sh gives one)")
        lookup_figure(args)


if __name__ == "__main__":
    main()
