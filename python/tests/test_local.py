"""framegraph without DDS: the batch contract through execute/batch, and the numpy functions,
checked against `framegraph batch --local` and against scipy."""
import json
import subprocess

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import framegraph

TOL = 1e-12
RNG = np.random.default_rng(20261217)

SEQUENCES = ["ZYX", "xyz", "XYZ", "zyx", "ZXZ", "zxz", "YZY", "xzy", "YXZ", "zyz"]


def cli_batch_local(framegraph_cli, requests):
    """What `framegraph batch --local` prints for these request lines, parsed."""
    text = "".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in requests)
    out = subprocess.run([framegraph_cli, "batch", "--local"], input=text, capture_output=True, text=True, check=True,
                         timeout=60)
    return [json.loads(line) for line in out.stdout.splitlines()]


def random_quaternions(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def scipy_from_wxyz(q):
    q = np.asarray(q, dtype=float)
    return Rotation.from_quat(np.concatenate([q[..., 1:], q[..., :1]], axis=-1))


def rotation_error(a, b):
    """Geodesic angle between two scipy Rotations (batches), radians."""
    return (a.inv() * b).magnitude()


SESSION = [
    {"op": "set", "parent": "world", "child": "base", "stamp": 1, "translation": {"x": 0, "y": 0, "z": 0},
     "rotation": {"w": 1, "x": 0, "y": 0, "z": 0}},
    {"op": "set", "parent": "world", "child": "base", "stamp": 3, "translation": {"x": 2, "y": 4, "z": -6},
     "rotation": {"w": 0.7071067811865476, "x": 0, "y": 0, "z": 0.7071067811865476}, "id": "s2"},
    {"op": "set", "parent": "base", "child": "laser", "static": True, "translation": {"x": 0.2, "y": 0, "z": 0.3}},
    {"op": "lookup", "target": "world", "source": "base", "time": 2},
    {"op": "lookup", "target": "base", "source": "world", "time": 2.5},
    {"op": "lookup", "target": "world", "source": "laser"},
    {"op": "lookup", "target": "base", "target_time": 3, "source": "base", "source_time": 1, "fixed": "world"},
    {"op": "can_transform", "target": "world", "source": "base", "time": 5},
    {"op": "transform_point", "target": "world", "source": "laser", "time": 2, "point": {"x": 1, "y": 0, "z": 0}},
    {"op": "transform_pose", "target": "world", "source": "base", "time": 3,
     "pose": {"position": {"x": 1, "y": 0, "z": 0}, "orientation": {"w": 1, "x": 0, "y": 0, "z": 0}}},
    {"op": "frames"},
    {"op": "convert", "from": {"rpy": {"roll": 0.1, "pitch": 0.2, "yaw": 0.3}}, "to": "quaternion"},
    {"op": "convert", "from": {"quaternion": {"w": 0.7071067811865476, "x": 0, "y": 0.7071067811865476, "z": 0}},
     "to": "euler", "sequence": "ZYX", "degrees": True},
    {"op": "lookup", "target": "world", "source": "base", "time": 5, "id": 42},
    {"op": "lookup", "target": "world", "source": "camera"},
    {"op": "lookup", "target": "world", "source": "base", "time": "2"},
    {"op": "lookup", "target": "world", "source": "base", "time": -1},
    {"op": "convert", "from": {"quaternion": {"w": 0, "x": 0, "y": 0, "z": 0}}, "to": "matrix"},
    {"op": "frames", "extra": 1},
    [1, 2],
    "this line is not JSON",
]


def test_batch_answers_what_batch_local_prints(framegraph_cli):
    requests = SESSION + [
        {"op": "convert", "from": {"quaternion": dict(zip("wxyz", map(float, q)))}, "to": to,
         **({"sequence": seq} if to == "euler" else {})}
        for q in random_quaternions(20)
        for to, seq in [("matrix", None), ("euler", "ZXZ"), ("rpy", None), ("axis_angle", None),
                        ("rotation_vector", None)]
    ]
    expected = cli_batch_local(framegraph_cli, requests)
    got = framegraph.batch(requests)  # a str is taken as a JSON line as it is
    assert got == expected
    assert len(got) > 100
    # Spot checks that the comparison compares something.
    assert got[3]["translation"] == {"x": 1.0, "y": 2.0, "z": -3.0}
    assert got[13]["id"] == 42 and got[13]["error"]["detail"] == "future"
    assert got[16]["error"]["code"] == "INVALID_ARGUMENT"
    assert got[19]["error"]["code"] == "PARSE"  # an array
    assert got[20]["error"]["message"].startswith("not valid JSON")


def test_execute_is_one_fresh_line():
    reply = framegraph.execute({"op": "convert", "from": {"rpy": {"roll": 0, "pitch": 0, "yaw": 90, "degrees": True}},
                                "to": "quaternion", "id": "a"})
    assert reply["ok"] is True and reply["id"] == "a"
    q = reply["result"]["quaternion"]
    assert abs(q["w"] - np.sqrt(0.5)) < 1e-15 and abs(q["z"] - np.sqrt(0.5)) < 1e-15
    # A fresh graph each time: nothing set before.
    assert framegraph.execute({"op": "frames"}) == {"ok": True, "frames": []}
    # numpy values inside a request are accepted.
    reply = framegraph.execute({"op": "convert", "from": {"rotation_vector": np.array([0.0, 0.0, np.pi / 2])},
                                "to": "quaternion"})
    assert reply["ok"]
    # NaN cannot be spelt in JSON: PARSE, as from a file.
    reply = framegraph.execute({"op": "convert", "from": {"rotation_vector": [float("nan"), 0, 0]}, "to": "matrix"})
    assert reply["ok"] is False and reply["error"]["code"] == "PARSE"


def test_graph_keeps_state_and_raises_contract_errors():
    g = framegraph.Graph()
    g.set("world", "base", [1, 2, 3], [1, 0, 0, 0], stamp=1.0)
    g.set("world", "base", [3, 2, 1], [0, 0, 0, 1], stamp=3.0)
    t = g.lookup("world", "base", 2.0)
    assert t.stamp == 2.0
    np.testing.assert_allclose(t.translation, [2, 2, 2], atol=1e-15)
    assert t.matrix.shape == (4, 4) and t.quaternion.shape == (4,)
    np.testing.assert_allclose(t.matrix[:3, :3], scipy_from_wxyz(t.quaternion).as_matrix(), atol=TOL)
    assert g.lookup("world", "base").stamp == 3.0  # None: latest
    assert g.can_transform("world", "base", 2.5) and not g.can_transform("world", "base", 9.0)
    with pytest.raises(framegraph.ExtrapolationError) as e:
        g.lookup("world", "base", 9.0)
    assert e.value.code == "EXTRAPOLATION" and e.value.detail == "future"
    assert isinstance(e.value, framegraph.Error)
    with pytest.raises(framegraph.LookupError) as e:
        g.lookup("world", "nope")
    assert e.value.code == "LOOKUP" and "nope" in e.value.message
    assert isinstance(e.value, LookupError)  # the builtin too
    g.set("elsewhere", "island", [0, 0, 0], [1, 0, 0, 0], static=True)
    with pytest.raises(framegraph.ConnectivityError):
        g.lookup("world", "island")
    with pytest.raises(framegraph.InvalidArgumentError) as e:
        g.set("world", "bad", [0, 0, 0], [0, 0, 0, 0], stamp=3.0)
    assert e.value.code == "INVALID_ARGUMENT" and "1e-12" in e.value.message
    assert isinstance(e.value, ValueError)
    with pytest.raises(framegraph.InvalidArgumentError) as e:
        g.lookup("world", "base", -1.0)
    assert "must not be negative" in e.value.message
    points = RNG.normal(size=(5, 3))
    X = g.lookup("world", "base", 2.0)
    np.testing.assert_allclose(g.transform_points("world", "base", points, 2.0),
                               points @ X.matrix[:3, :3].T + X.translation, atol=1e-14)


# ---------------------------------------------------------------------------------------------
# Conversions over arrays, against scipy (1e-12 rad), every representation in and out.

def as_inputs(ref, n):
    """The same rotations in every input representation, with scipy computing each."""
    q_xyzw = ref.as_quat()
    rotvec = ref.as_rotvec()
    angle = np.linalg.norm(rotvec, axis=1)
    axis = rotvec / angle[:, None]
    inputs = {
        ("quaternion", None, False): np.concatenate([q_xyzw[:, 3:], q_xyzw[:, :3]], axis=1) * RNG.uniform(0.5, 2, (n, 1)),
        ("matrix", None, False): ref.as_matrix(),
        ("rotation_vector", None, False): rotvec,
        ("axis_angle", None, False): np.concatenate([axis * 3.0, angle[:, None]], axis=1),
        ("axis_angle", None, True): np.concatenate([axis, np.degrees(angle)[:, None]], axis=1),
    }
    return inputs


def read_back(values, kind, sequence, degrees):
    """A scipy Rotation from framegraph's output array."""
    if kind == "quaternion":
        assert np.all(values[:, 0] >= 0)
        np.testing.assert_allclose(np.linalg.norm(values, axis=1), 1, atol=1e-15)
        return scipy_from_wxyz(values)
    if kind == "matrix":
        return Rotation.from_matrix(values)
    if kind == "euler":
        return Rotation.from_euler(sequence, values, degrees=degrees)
    if kind == "rpy":
        return Rotation.from_euler("xyz", values, degrees=degrees)
    if kind == "axis_angle":
        np.testing.assert_allclose(np.linalg.norm(values[:, :3], axis=1), 1, atol=1e-15)
        angle = np.radians(values[:, 3]) if degrees else values[:, 3]
        return Rotation.from_rotvec(values[:, :3] * angle[:, None])
    assert kind == "rotation_vector"
    return Rotation.from_rotvec(values)


OUTPUTS = [("quaternion", None, False), ("matrix", None, False), ("rotation_vector", None, False),
           ("axis_angle", None, False), ("axis_angle", None, True), ("rpy", None, False), ("rpy", None, True)] + [
    ("euler", s, d) for s in SEQUENCES for d in (False, True)]


@pytest.mark.parametrize("out", OUTPUTS, ids=lambda o: f"{o[0]}-{o[1]}-{'deg' if o[2] else 'rad'}")
def test_convert_matches_scipy_in_every_representation(out):
    n = 300
    ref = Rotation.from_quat(RNG.normal(size=(n, 4)))
    inputs = as_inputs(ref, n)
    # Euler and rpy inputs: random angles, scipy builds the reference from them.
    for seq in SEQUENCES:
        angles = RNG.uniform(-np.pi, np.pi, (n, 3))
        inputs[("euler", seq, False)] = angles
    rpy = RNG.uniform(-np.pi, np.pi, (n, 3))
    inputs[("rpy", None, True)] = np.degrees(rpy)
    refs = {key: ref for key in inputs}
    for seq in SEQUENCES:
        refs[("euler", seq, False)] = Rotation.from_euler(seq, inputs[("euler", seq, False)])
    refs[("rpy", None, True)] = Rotation.from_euler("xyz", rpy)

    kind, sequence, degrees = out
    for (from_kind, from_seq, from_deg), values in inputs.items():
        got = framegraph.convert(values, from_kind, kind, sequence=from_seq, degrees=from_deg,
                                 to_sequence=sequence, to_degrees=degrees)
        assert got.shape[0] == n
        err = rotation_error(refs[(from_kind, from_seq, from_deg)], read_back(got, kind, sequence, degrees))
        assert err.max() < TOL, (from_kind, from_seq, kind, sequence, err.max())


def test_convert_values_equal_scipy_where_unique():
    ref = Rotation.from_quat(RNG.normal(size=(500, 4)))
    m = framegraph.convert(ref.as_quat()[:, [3, 0, 1, 2]], "quaternion", "matrix")
    np.testing.assert_allclose(m, ref.as_matrix(), rtol=0, atol=4e-15)
    rv = framegraph.convert(m, "matrix", "rotation_vector")
    np.testing.assert_allclose(rv, ref.as_rotvec(), rtol=0, atol=1e-13)
    # Shapes: a single rotation, and a leading (2, 3) batch.
    single = framegraph.convert(np.array([0.0, 0.0, np.pi / 2]), "rotation_vector", "quaternion")
    assert single.shape == (4,)
    np.testing.assert_allclose(single, [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-16)
    batch = framegraph.convert(RNG.normal(size=(2, 3, 4)), "quaternion", "matrix")
    assert batch.shape == (2, 3, 3, 3)


def test_convert_equals_the_contract_element_by_element():
    q = random_quaternions(30)
    arrays = framegraph.convert(q, "quaternion", "euler", to_sequence="zxz", to_degrees=True)
    replies = framegraph.batch([{"op": "convert", "from": {"quaternion": dict(zip("wxyz", map(float, qi)))},
                                 "to": "euler", "sequence": "zxz", "degrees": True} for qi in q])
    assert [r["result"]["euler"]["angles"] for r in replies] == arrays.tolist()  # bit for bit
    # The direct paths (quaternion, matrix, rotation_vector in and out) too.
    m = framegraph.convert(q * 3.0, "quaternion", "matrix")
    replies = framegraph.batch([{"op": "convert", "from": {"quaternion": dict(zip("wxyz", map(float, qi * 3.0)))},
                                 "to": "matrix"} for qi in q])
    assert [r["result"]["matrix"] for r in replies] == m.tolist()
    rv = framegraph.convert(m, "matrix", "rotation_vector")
    replies = framegraph.batch([{"op": "convert", "from": {"matrix": mi.tolist()}, "to": "rotation_vector"} for mi in m])
    assert [r["result"]["rotation_vector"] for r in replies] == rv.tolist()
    back = framegraph.convert(rv, "rotation_vector", "quaternion")
    replies = framegraph.batch([{"op": "convert", "from": {"rotation_vector": v.tolist()}, "to": "quaternion"}
                                for v in rv])
    assert [list(r["result"]["quaternion"].values()) for r in replies] == back.tolist()


@pytest.mark.parametrize("values,args,needle", [
    (np.zeros((3, 4)), ("quaternion", "matrix"), 'field "values[0]": quaternion norm 0 is below 1e-12'),
    (np.diag([1.0, 1.0, -1.0]), ("matrix", "quaternion"), "det"),
    (np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]]), ("matrix", "quaternion"), "|R"),
    (np.array([[1.0, np.nan, 0, 0]]), ("quaternion", "matrix"), "values[0]"),
    (np.zeros((2, 3)), ("quaternion", "matrix"), "shape (..., 4)"),
    (np.zeros((1, 4)), ("axis_angle", "matrix"), "axis"),
    (np.zeros((1, 3)), ("euler", "matrix"), '"sequence" is required'),
    (np.zeros((1, 4)), ("quaternion", "euler"), '"to_sequence" is required'),
    (np.zeros((1, 4)), ("quaternion", "quat"), 'field "to" must be one of'),
])
def test_convert_refuses_bad_input_naming_the_field(values, args, needle):
    with pytest.raises(framegraph.InvalidArgumentError) as e:
        framegraph.convert(values, *args)
    assert e.value.code == "INVALID_ARGUMENT"
    assert needle in str(e.value), str(e.value)


def test_bad_euler_sequence():
    with pytest.raises(framegraph.InvalidArgumentError) as e:
        framegraph.convert(np.zeros(3), "euler", "matrix", sequence="ZZX")
    assert "ZZX" in str(e.value)


# ---------------------------------------------------------------------------------------------
# The algebra, against scipy.

def wxyz(r):
    q = r.as_quat()
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def test_compose_inverse_apply_angle_match_scipy():
    n = 400
    a = Rotation.from_quat(RNG.normal(size=(n, 4)))
    b = Rotation.from_quat(RNG.normal(size=(n, 4)))
    ab = framegraph.compose(wxyz(a), wxyz(b))
    assert rotation_error(a * b, scipy_from_wxyz(ab)).max() < TOL
    # Broadcasting one against many, and in another representation.
    ab1 = framegraph.compose(a[0].as_matrix(), b.as_matrix(), kind="matrix")
    assert ab1.shape == (n, 3, 3)
    assert rotation_error(a[0] * b, Rotation.from_matrix(ab1)).max() < TOL
    inv = framegraph.inverse(a.as_rotvec(), kind="rotation_vector")
    assert rotation_error(a.inv(), Rotation.from_rotvec(inv)).max() < TOL
    v = RNG.normal(size=(n, 3)) * 10
    got = framegraph.apply(wxyz(a), v)
    expected = a.apply(v)
    assert (np.linalg.norm(got - expected, axis=1) / np.linalg.norm(expected, axis=1)).max() < TOL
    got1 = framegraph.apply(wxyz(a[0]), v)
    np.testing.assert_allclose(got1, a[0].apply(v), rtol=1e-12, atol=1e-13)
    ang = framegraph.angle(wxyz(a), wxyz(b))
    np.testing.assert_allclose(ang, (a.inv() * b).magnitude(), rtol=0, atol=TOL)
    assert np.all((ang >= 0) & (ang <= np.pi))
    deg = framegraph.angle(a.as_euler("ZYX", degrees=True), b.as_euler("ZYX", degrees=True), kind="euler",
                           sequence="ZYX", degrees=True)
    np.testing.assert_allclose(deg, ang, atol=1e-11)  # the angle stays in radians


def test_slerp_matches_scipy():
    from scipy.spatial.transform import Slerp
    for _ in range(50):
        ends = Rotation.from_quat(RNG.normal(size=(2, 4)))
        t = RNG.uniform(0, 1, 17)
        t[0], t[-1] = 0.0, 1.0
        got = framegraph.slerp(wxyz(ends[0]), wxyz(ends[1]), t)
        assert got.shape == (17, 4)
        # scipy's Slerp takes the short path between the two as given; make the given pair short.
        q = ends.as_quat()
        if np.dot(q[0], q[1]) < 0:
            q[1] = -q[1]
        expected = Slerp([0, 1], Rotation.from_quat(q))(t)
        assert rotation_error(expected, scipy_from_wxyz(got)).max() < TOL
    with pytest.raises(framegraph.InvalidArgumentError, match=r't\[1\]'):
        framegraph.slerp([1, 0, 0, 0], [0, 1, 0, 0], [0.5, 1.5])


def test_mean_is_scipys_weighted_chordal_mean():
    for _ in range(50):
        n = RNG.integers(1, 12)
        r = Rotation.from_quat(RNG.normal(size=(n, 4)))
        w = RNG.uniform(0, 3, n)
        got = framegraph.mean(wxyz(r), w)
        assert got.shape == (4,)
        assert rotation_error(r.mean(weights=w), scipy_from_wxyz(got)) < TOL
        # Signs of the inputs do not matter (q and -q are one rotation).
        flipped = wxyz(r) * RNG.choice([-1, 1], (n, 1))
        assert rotation_error(r.mean(), scipy_from_wxyz(framegraph.mean(flipped))) < TOL


@pytest.mark.parametrize("weights,needle", [
    ([1.0, -1.0], 'field "weights[1]" must not be negative'),
    ([0.0, 0.0], 'must not be all zero'),
    ([1.0, float("nan")], 'field "weights[1]" must be finite'),
    ([1.0], 'one weight per rotation'),
])
def test_mean_refuses_bad_weights(weights, needle):
    with pytest.raises(framegraph.InvalidArgumentError) as e:
        framegraph.mean(random_quaternions(2), weights)
    assert needle in str(e.value)


def test_algebra_refuses_bad_input():
    with pytest.raises(framegraph.InvalidArgumentError, match="rotations"):
        framegraph.mean(np.zeros((0, 4)))
    with pytest.raises(framegraph.InvalidArgumentError, match=r'field "a\[1\]": quaternion norm 0'):
        framegraph.compose(np.array([[1.0, 0, 0, 0], [0, 0, 0, 0]]), [1, 0, 0, 0])
    with pytest.raises(framegraph.InvalidArgumentError, match="do not broadcast"):
        framegraph.compose(random_quaternions(2), random_quaternions(3))
    with pytest.raises(framegraph.InvalidArgumentError, match=r'vectors\[0\]'):
        framegraph.apply([1, 0, 0, 0], [[np.nan, 0, 0]])
    with pytest.raises(framegraph.InvalidArgumentError, match="det"):
        framegraph.inverse(np.diag([1.0, -1.0, 1.0]), kind="matrix")


def test_time_arguments():
    g = framegraph.Graph()
    g.set("world", "base", [0, 0, 0], [1, 0, 0, 0], stamp=np.float64(2.0))
    assert g.lookup("world", "base", np.int64(2)).stamp == 2.0
    assert g.lookup("world", "base", 0).stamp == 2.0  # 0: latest, as at the edges
    for bad in ("2", True, [2.0]):
        with pytest.raises(framegraph.InvalidArgumentError, match='field "time" must be seconds'):
            g.lookup("world", "base", bad)
    with pytest.raises(framegraph.InvalidArgumentError, match='field "time" must be finite'):
        g.lookup("world", "base", float("nan"))
    with pytest.raises(framegraph.InvalidArgumentError, match="outside the range the DDS wire carries"):
        g.lookup("world", "base", 2.0**32)
