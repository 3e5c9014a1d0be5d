"""Fixtures of the Python module's tests (ctest -L python, python/CMakeLists.txt).

ctest runs pytest with PYTHONPATH=build/python, FRAMEGRAPH_BIN=build/bin and, through
tests/testing/with_test_domain.sh, FRAMEGRAPH_TEST_DOMAIN set to a DDS domain claimed for this run.
"""
import os
import subprocess
import time

import pytest

import framegraph


def _bin(name):
    directory = os.environ.get("FRAMEGRAPH_BIN")
    if not directory:
        pytest.skip("FRAMEGRAPH_BIN is not set (run through ctest)")
    return os.path.join(directory, name)


@pytest.fixture(scope="session")
def framegraph_cli():
    """Path of the `framegraph` CLI of this build."""
    return _bin("framegraph")


@pytest.fixture(scope="session")
def domain():
    value = os.environ.get("FRAMEGRAPH_TEST_DOMAIN")
    if value is None:
        pytest.skip("FRAMEGRAPH_TEST_DOMAIN is not set (ctest claims one: tests/testing/with_test_domain.sh)")
    return int(value)


@pytest.fixture(scope="session")
def server(domain, tmp_path_factory):
    """A framegraphd on the claimed domain (loopback, the embedded default config), stopped at the end."""
    log = tmp_path_factory.mktemp("framegraphd") / "server.log"
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI", None)
    with open(log, "w") as out:
        process = subprocess.Popen(
            ["timeout", "170", _bin("framegraphd"), "--domain", str(domain), "--no-ros2", "--log-level", "warn"],
            stdout=out, stderr=subprocess.STDOUT, env=env)
    try:
        client = framegraph.Client(domain, timeout=2.0)
        deadline = time.monotonic() + 20
        while not client.wait_for_server(1.0):
            if process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("framegraphd did not come up: " + log.read_text())
        del client
        yield process
    finally:
        process.terminate()
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@pytest.fixture
def client(server, domain):
    c = framegraph.Client(domain, timeout=2.0)
    assert c.wait_for_server(5.0)
    yield c
    del c
