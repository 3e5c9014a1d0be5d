"""framegraph.Client against a real framegraphd on this run's claimed DDS domain (loopback)."""
import asyncio
import json
import os
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import framegraph

Q_YAW90 = [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)]


def test_set_lookup_and_the_result_class(client):
    client.set("world", "py_base", [1.0, 2.0, 3.0], [1, 0, 0, 0], stamp=10.0)
    client.set("world", "py_base", [3.0, 2.0, 1.0], Q_YAW90, stamp=12.0)
    t = client.lookup("world", "py_base", 11.0)
    assert isinstance(t, framegraph.Transform)
    assert t.stamp == 11.0 and t.target == "world" and t.source == "py_base"
    np.testing.assert_allclose(t.translation, [2, 2, 2], atol=1e-15)
    expected = Rotation.from_euler("z", 45, degrees=True)
    assert (expected.inv() * Rotation.from_matrix(t.matrix[:3, :3])).magnitude() < 1e-12
    assert t.quaternion[0] > 0 and abs(np.linalg.norm(t.quaternion) - 1) < 1e-15
    assert client.lookup("world", "py_base").stamp == 12.0  # None: latest
    assert client.can_transform("world", "py_base", 11.5)
    assert not client.can_transform("world", "py_base", 20.0)
    points = np.array([[1.0, 0, 0], [0, 1, 0]])
    got = client.transform_points("world", "py_base", points, 12.0)
    np.testing.assert_allclose(got, [[3, 3, 1], [2, 2, 1]], atol=1e-15)
    names = [f["name"] for f in client.frames()]
    assert "py_base" in names


def test_the_benchmark_hook_times_real_lookups(client):
    # python/bench/python_bench.py compares Client.lookup with this C++ loop over the same client.
    client.set("world", "py_timed", [1.0, 0, 0], [1, 0, 0, 0], static=True)
    us = client._time_cpp_lookups("world", "py_timed", 20)
    assert len(us) == 20 and all(u > 0 for u in us)
    with pytest.raises(framegraph.LookupError):
        client._time_cpp_lookups("world", "py_timed_missing", 1)
    with pytest.raises(framegraph.InvalidArgumentError, match='"n"'):
        client._time_cpp_lookups("world", "py_timed", 0)


def test_errors_carry_the_contract_codes(client):
    client.set("world", "py_err", [0, 0, 0], [1, 0, 0, 0], stamp=5.0)
    with pytest.raises(framegraph.LookupError) as e:
        client.lookup("world", "py_missing")
    assert e.value.code == "LOOKUP" and "py_missing" in e.value.message
    with pytest.raises(framegraph.ExtrapolationError) as e:
        client.lookup("world", "py_err", 1.0)
    assert e.value.detail == "no_data" or e.value.detail == "past"
    client.set("py_island_root", "py_island", [0, 0, 0], [1, 0, 0, 0], static=True)
    with pytest.raises(framegraph.ConnectivityError):
        client.lookup("world", "py_island")
    with pytest.raises(framegraph.InvalidArgumentError):
        client.set("world", "py_bad", [0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(framegraph.InvalidArgumentError, match="negative"):
        client.lookup("world", "py_err", -3.0)
    t0 = time.monotonic()
    with pytest.raises(framegraph.TimeoutError) as e:
        client.wait_for_transform("world", "py_never", timeout=0.3)
    assert e.value.code == "TIMEOUT" and isinstance(e.value, TimeoutError)
    assert time.monotonic() - t0 >= 0.25


def test_execute_answers_as_batch_over_dds(client, framegraph_cli, domain):
    requests = [
        {"op": "set", "parent": "world", "child": "py_exec", "stamp": 1, "translation": {"x": 1, "y": 0, "z": 0},
         "rotation": {"w": 1, "x": 0, "y": 0, "z": 0}},
        {"op": "set", "parent": "world", "child": "py_exec", "stamp": 3, "translation": {"x": 2, "y": 4, "z": -6},
         "rotation": {"w": 0.7071067811865476, "x": 0, "y": 0, "z": 0.7071067811865476}, "id": "s2"},
        {"op": "lookup", "target": "world", "source": "py_exec", "time": 2},
        {"op": "lookup", "target": "py_exec", "target_time": 3, "source": "py_exec", "source_time": 1,
         "fixed": "world"},
        {"op": "can_transform", "target": "world", "source": "py_exec", "time": 5},
        {"op": "transform_point", "target": "world", "source": "py_exec", "time": 2,
         "point": {"x": 1, "y": 0, "z": 0}},
        {"op": "lookup", "target": "world", "source": "py_exec", "time": 5, "id": 7},
        {"op": "lookup", "target": "world", "source": "py_nope"},
        {"op": "convert", "from": {"rpy": {"roll": 0.1, "pitch": 0.2, "yaw": 0.3}}, "to": "matrix"},
        {"op": "lookup", "target": "world", "source": "py_exec", "time": "2"},
        "not json",
    ]
    text = "".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in requests)
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI", None)
    out = subprocess.run([framegraph_cli, "batch", "--domain", str(domain), "--timeout", "5"], input=text,
                         capture_output=True, text=True, timeout=60, env=env)
    assert out.returncode == 0, out.stderr
    expected = [json.loads(line) for line in out.stdout.splitlines()]
    # The CLI set them first; setting the same stamps again replaces them with the same values.
    got = [client.execute(r) for r in requests]
    assert got == expected
    assert got[2]["ok"] and got[6]["id"] == 7 and got[7]["error"]["code"] == "LOOKUP"
    # The same through one batched round trip, and the same as the local graph for the graph-free op.
    assert client.batch(requests) == expected
    assert framegraph.execute(requests[8]) == expected[8]


def test_wait_for_transform_releases_the_gil(client, domain):
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    def publish_later():
        time.sleep(0.4)
        other = framegraph.Client(domain)
        other.set("world", "py_later", [1, 0, 0], [1, 0, 0, 0], stamp=100.0)

    counter = threading.Thread(target=count)
    publisher = threading.Thread(target=publish_later)
    counter.start()
    publisher.start()
    try:
        t = client.wait_for_transform("world", "py_later", 100.0, timeout=10.0)
    finally:
        stop.set()
        counter.join()
        publisher.join()
    np.testing.assert_allclose(t.translation, [1, 0, 0])
    # The other thread ran all along (a held GIL would have stopped it for the whole wait).
    assert len(ticks) > 50


def test_many_threads(client):
    client.set("world", "py_mt", [0, 0, 1], [1, 0, 0, 0], static=True)
    errors = []
    results = []

    def work(k):
        try:
            for _ in range(50):
                t = client.lookup("world", "py_mt")
                results.append(float(t.translation[2]))
                with pytest.raises(framegraph.LookupError):
                    client.lookup("world", f"py_absent_{k}")
        except Exception as exc:  # noqa: BLE001  (reported below)
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    assert results == [1.0] * 400


def test_pose_subscription_calls_back_holding_the_gil(client):
    client.set("world", "py_stream", [0, 0, 0], [1, 0, 0, 0], stamp=50.0)
    client.create_pose_stream("py_s1", "world", "py_stream", 0.0)
    got = []
    seen = threading.Event()

    def on_pose(transform, seq):
        got.append((transform.stamp, float(transform.translation[0]), seq))  # Python work: needs the GIL
        if transform.stamp >= 52.0:
            seen.set()

    with client.subscribe_pose("py_s1", on_pose) as sub:
        for k in range(1, 3):
            client.set("world", "py_stream", [float(k), 0, 0], [1, 0, 0, 0], stamp=50.0 + k)
        assert seen.wait(10), got
        assert sub.received >= 1
    assert sub.closed
    n = len(got)
    client.set("world", "py_stream", [9.0, 0, 0], [1, 0, 0, 0], stamp=60.0)
    time.sleep(0.3)
    assert len(got) == n  # closed: no more callbacks
    assert got[-1][1] == 2.0
    client.delete_pose_stream("py_s1")


def test_lookup_async(client):
    client.set("world", "py_async", [0, 5, 0], [1, 0, 0, 0], static=True)

    async def main():
        results = await asyncio.gather(*[client.lookup_async("world", "py_async") for _ in range(20)])
        with pytest.raises(framegraph.LookupError):
            await client.lookup_async("world", "py_async_missing")
        return results

    results = asyncio.run(main())
    assert [float(r.translation[1]) for r in results] == [5.0] * 20


def test_batch_and_execute_async(client):
    client.set("world", "py_async_b", [1, 2, 3], [1, 0, 0, 0], static=True)
    requests = [{"op": "lookup", "target": "world", "source": "py_async_b"},
                {"op": "can_transform", "target": "world", "source": "py_async_missing"},
                {"op": "lookup", "target": "world"},  # refused by the parser: its error in its place
                '{"op":"angle","a":{"rotation_vector":[0,0,0]},"b":{"rotation_vector":[0,0,0.5]}}']

    async def main():
        gathered = await asyncio.gather(*[client.batch_async(requests) for _ in range(8)])
        one = await client.execute_async({"op": "lookup", "target": "world", "source": "py_async_b", "id": 7})
        empty = await client.batch_async([])
        return gathered, one, empty

    gathered, one, empty = asyncio.run(main())
    expected = client.batch(requests)
    assert expected[0]["ok"] and expected[0]["translation"] == {"x": 1.0, "y": 2.0, "z": 3.0}
    assert expected[1]["ok"] and expected[1]["possible"] is False
    assert not expected[2]["ok"] and expected[2]["error"]["code"] == "PARSE"
    assert expected[3]["angle"] == 0.5
    assert all(replies == expected for replies in gathered)
    assert one == client.execute({"op": "lookup", "target": "world", "source": "py_async_b", "id": 7})
    assert one["id"] == 7
    assert empty == []


def test_broadcasters(client, domain):
    b = client.broadcaster("py_test")
    s = client.static_broadcaster("py_test_static")
    s.send("world", "py_static_b", [0, 0, 2], [1, 0, 0, 0])
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        b.send("world", "py_dyn_b", [1, 1, 1], [1, 0, 0, 0], stamp=70.0)
        if client.can_transform("world", "py_dyn_b") and client.can_transform("world", "py_static_b"):
            break
        time.sleep(0.05)
    assert client.lookup("world", "py_static_b").translation[2] == 2.0
    assert client.lookup("world", "py_dyn_b", 70.0).stamp == 70.0


def _exits_cleanly(script, domain, runs):
    """Runs `script` (argv: domain, run number) `runs` times; each must print "exiting" and exit 0."""
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI", None)
    for run in range(runs):
        out = subprocess.run([sys.executable, "-c", script, str(domain), str(run)], capture_output=True, text=True,
                             timeout=60, env=env)
        assert out.returncode == 0, (run, out.returncode, out.stderr[-2000:])
        assert "exiting" in out.stdout


def test_interpreter_exit_with_live_subscriptions(server, domain):
    """A process that exits while samples stream (200 Hz) into live subscriptions exits cleanly."""
    script = textwrap.dedent("""
        import sys, threading, time, framegraph
        c = framegraph.Client(int(sys.argv[1]))
        frame, stream = "py_exit_" + sys.argv[2], "py_exit_s" + sys.argv[2]
        assert c.wait_for_server(5)
        c.set("world", frame, [0, 0, 0], [1, 0, 0, 0], stamp=1.0)
        c.create_pose_stream(stream, "world", frame, 200.0)
        got = threading.Event()
        subs = [c.subscribe_pose(stream, lambda t, seq: got.set()) for _ in range(3)]
        assert got.wait(10)
        time.sleep(0.3)
        print("exiting", flush=True)
    """)
    _exits_cleanly(script, domain, runs=3)


def test_interpreter_exit_with_daemon_threads_inside_calls(server, domain):
    """A process that exits while daemon threads are inside calls (sets, and lookups that fail and
    raise) exits cleanly: each thread parks at its next return to Python instead of being unwound
    by CPython's pthread_exit through the module (which aborted 2 exits in 6 before the exit gate,
    CloseTheGilGate)."""
    script = textwrap.dedent("""
        import sys, threading, time, framegraph
        c = framegraph.Client(int(sys.argv[1]))
        assert c.wait_for_server(5)
        calls = [0]
        def setter(i):
            while True:
                c.set("world", "py_daemon_%s_%d" % (sys.argv[2], i), [0, 0, 0], [1, 0, 0, 0], stamp=1.0)
                calls[0] += 1
        def failer():
            while True:
                try:
                    c.lookup("world", "py_no_such_frame")
                except framegraph.LookupError:
                    calls[0] += 1
        for i in range(3):
            threading.Thread(target=setter, args=(i,), daemon=True).start()
        for _ in range(3):
            threading.Thread(target=failer, daemon=True).start()
        time.sleep(0.3)
        assert calls[0] > 0
        print("exiting", flush=True)
    """)
    _exits_cleanly(script, domain, runs=8)
