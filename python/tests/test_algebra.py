"""The batch contract's rotation and pose algebra through framegraph.execute/batch (the same
core::Execute as `framegraph batch --local`), against scipy: the random cases and refusals of
tests/integration/cli/algebra_crosscheck.py, in every representation."""
import os
import sys

import pytest

import framegraph

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tests", "integration", "cli"))
import algebra_crosscheck  # noqa: E402


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_algebra_matches_scipy_in_every_representation(seed):
    checker = algebra_crosscheck.run(framegraph.batch, n_cases=24, seed=seed)
    assert not checker.failures, "\n".join(checker.failures[:5])
    assert checker.passed == 24 * 9 + len(algebra_crosscheck.BAD)
    assert checker.max_rad <= algebra_crosscheck.TOL_RAD
    assert checker.max_rel <= algebra_crosscheck.TOL_REL


def test_execute_answers_one_algebra_request():
    reply = framegraph.execute({"op": "compose", "rotations": [{"rotation_vector": [0, 0, 0.25]},
                                                               {"rotation_vector": [0, 0, 0.5]}],
                                "to": "rotation_vector"})
    assert reply["ok"] is True
    assert reply["result"]["rotation_vector"] == pytest.approx([0, 0, 0.75], abs=1e-15)


def test_refusal_names_the_field():
    reply = framegraph.execute({"op": "slerp", "a": {"rpy": {"roll": 0, "pitch": 0, "yaw": 0}},
                                "b": {"quaternion": {"w": 0, "x": 0, "y": 0, "z": 0}}, "t": [0.5]})
    assert reply["ok"] is False
    assert reply["error"]["code"] == "INVALID_ARGUMENT"
    assert reply["error"]["message"].startswith("b.quaternion: quaternion norm 0")
