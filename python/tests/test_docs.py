"""Every Python example of docs/python.md runs (the DDS ones against this run's framegraphd)."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

import framegraph

# The package under test, whatever the working directory of the example.
PACKAGE_PARENT = os.path.dirname(os.path.dirname(os.path.abspath(framegraph.__file__)))

DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "python.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)


def run(code, tmp_path, args=()):
    script = tmp_path / "example.py"
    script.write_text(code)
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI", None)
    env["PYTHONPATH"] = PACKAGE_PARENT
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=60,
                          cwd=tmp_path, env=env)


def test_the_doc_has_examples():
    assert len(BLOCKS) >= 5


@pytest.mark.parametrize("index", [i for i, b in enumerate(BLOCKS) if "Client(" not in b])
def test_local_example_runs(index, tmp_path):
    out = run(BLOCKS[index], tmp_path)
    assert out.returncode == 0, out.stderr


def test_tf2_echo_example(server, domain, client, tmp_path):
    (code,) = [b for b in BLOCKS if "tf2_echo" in b or "At time" in b]
    assert len(code.strip().splitlines()) <= 10
    client.set("world", "doc_base", [1.0, 2.0, 3.0], [1, 0, 0, 0], static=True)
    out = run(code, tmp_path, ["world", "doc_base", str(domain), "2"])
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("Translation: [1. 2. 3.]") == 2, out.stdout


def test_trajectory_example(server, domain, tmp_path):
    (code,) = [b for b in BLOCKS if "trajectory" in b]
    out = run(code.replace("framegraph.Client(0)", f"framegraph.Client({domain})"), tmp_path)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "trajectory.png").exists() or "matplotlib is not installed" in out.stdout
