"""The batch contract's rotation and pose algebra (docs/batch.md, "Algebra") against scipy.

Random cases (seeded) of every op, with inputs in every representation and results asked in every
representation, plus bad inputs that must be INVALID_ARGUMENT naming the field. One reference, three
paths: run as a script it drives a command that speaks the JSON-lines contract,

    algebra_crosscheck.py [--cases N] [--seed S] -- framegraph batch --local
    algebra_crosscheck.py -- framegraph batch --domain 7

and python/tests imports it to check framegraph.batch. Agreement: result rotations within 1e-12 rad
(geodesic angle between ours and scipy's), vectors and translations within 1e-12 relative.
Exit 0 and a closing "N passed, 0 failed" line when every case agrees.
"""
import json
import math
import subprocess
import sys

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

TOL_RAD = 1e-12
TOL_REL = 1e-12
KINDS = ["quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector"]
SEQUENCES = ["ZYX", "xyz", "ZXZ", "yxy", "XYZ", "zyx", "YZY", "xzx"]


def rep_of(r, kind, rng):
    """r (a scipy Rotation) as the contract's REP of `kind`."""
    if kind == "quaternion":
        x, y, z, w = r.as_quat()
        s = -1.0 if rng.random() < 0.5 else 1.0  # either sign, any norm
        k = float(rng.uniform(0.5, 2.0))
        return {"quaternion": {"w": s * k * w, "x": s * k * x, "y": s * k * y, "z": s * k * z}}
    if kind == "matrix":
        return {"matrix": r.as_matrix().tolist()}
    if kind == "euler":
        seq = SEQUENCES[int(rng.integers(len(SEQUENCES)))]
        degrees = bool(rng.random() < 0.5)
        return {"euler": {"sequence": seq, "angles": r.as_euler(seq, degrees=degrees).tolist(), "degrees": degrees}}
    if kind == "rpy":
        roll, pitch, yaw = r.as_euler("xyz")
        return {"rpy": {"roll": roll, "pitch": pitch, "yaw": yaw}}
    if kind == "axis_angle":
        v = r.as_rotvec()
        angle = float(np.linalg.norm(v))
        axis = (v / angle).tolist() if angle > 0 else [1.0, 0.0, 0.0]
        return {"axis_angle": {"axis": [2 * a for a in axis], "angle": angle}}
    return {"rotation_vector": r.as_rotvec().tolist()}


def rotation_of(rep):
    """The scipy Rotation that a REP (input or output) stands for."""
    (kind, v), = rep.items()
    if kind == "quaternion":
        return Rotation.from_quat([v["x"], v["y"], v["z"], v["w"]])
    if kind == "matrix":
        return Rotation.from_matrix(v)
    if kind == "euler":
        return Rotation.from_euler(v["sequence"], v["angles"], degrees=v.get("degrees", False))
    if kind == "rpy":
        return Rotation.from_euler("xyz", [v["roll"], v["pitch"], v["yaw"]], degrees=v.get("degrees", False))
    if kind == "axis_angle":
        axis = np.asarray(v["axis"], dtype=float)
        angle = math.radians(v["angle"]) if v.get("degrees", False) else v["angle"]
        return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle)
    return Rotation.from_rotvec(v)


def output_args(kind, rng):
    args = {"to": kind}
    if kind == "euler":
        args["sequence"] = SEQUENCES[int(rng.integers(len(SEQUENCES)))]
    if kind in ("euler", "rpy", "axis_angle") and rng.random() < 0.5:
        args["degrees"] = True
    return args


def random_rotation(rng):
    return Rotation.from_quat(rng.normal(size=4))


def random_pose(rng):
    return rng.uniform(-10, 10, size=3), random_rotation(rng)


class Checker:
    def __init__(self):
        self.passed = 0
        self.failures = []
        self.max_rad = 0.0
        self.max_rel = 0.0

    def fail(self, request, reply, why):
        self.failures.append(f"{why}\n  request: {json.dumps(request)}\n  reply:   {json.dumps(reply)}")

    def rotation(self, got_rep, want, request, reply, kind):
        if set(got_rep) != {kind}:
            self.fail(request, reply, f"result is not a {kind}")
            return False
        err = float((want.inv() * rotation_of(got_rep)).magnitude())
        self.max_rad = max(self.max_rad, err)
        if err > TOL_RAD:
            self.fail(request, reply, f"rotation off by {err} rad")
            return False
        return True

    def vector(self, got, want, request, reply):
        want = np.asarray(want, dtype=float)
        err = float(np.linalg.norm(np.asarray(got, dtype=float) - want) / max(1.0, float(np.linalg.norm(want))))
        self.max_rel = max(self.max_rel, err)
        if err > TOL_REL:
            self.fail(request, reply, f"vector off by {err} (relative)")
            return False
        return True


def xyz(v):
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def make_cases(n, rng):
    """[(request, check(reply, checker) -> bool)]: n cases of every op."""
    cases = []
    for i in range(n):
        kind_in = KINDS[i % len(KINDS)]
        kind_out = KINDS[(i // len(KINDS) + i) % len(KINDS)]
        out = output_args(kind_out, rng)

        rs = [random_rotation(rng) for _ in range(int(rng.integers(1, 6)))]
        req = {"op": "compose", "rotations": [rep_of(r, KINDS[int(rng.integers(6))] if i % 2 else kind_in, rng)
                                              for r in rs], **out}
        want = rotation_of(req["rotations"][0])
        for rep in req["rotations"][1:]:
            want = want * rotation_of(rep)
        cases.append((req, lambda rep, c, req=req, want=want, k=kind_out: c.rotation(rep["result"], want, req, rep, k)))

        req = {"op": "inverse", "rotation": rep_of(random_rotation(rng), kind_in, rng), **out}
        want = rotation_of(req["rotation"]).inv()
        cases.append((req, lambda rep, c, req=req, want=want, k=kind_out: c.rotation(rep["result"], want, req, rep, k)))

        vectors = rng.uniform(-100, 100, size=(int(rng.integers(1, 5)), 3))
        req = {"op": "apply", "rotation": rep_of(random_rotation(rng), kind_in, rng), "vectors": vectors.tolist()}
        want = rotation_of(req["rotation"]).apply(vectors)

        def check_apply(rep, c, req=req, want=want):
            got = rep["vectors"]
            return len(got) == len(want) and all(c.vector(g, w, req, rep) for g, w in zip(got, want))
        cases.append((req, check_apply))

        t = sorted(rng.uniform(0, 1, size=int(rng.integers(1, 5))).tolist()) + [0.0, 1.0]
        req = {"op": "slerp", "a": rep_of(random_rotation(rng), kind_in, rng),
               "b": rep_of(random_rotation(rng), KINDS[int(rng.integers(6))], rng), "t": t, **out}
        a, b = rotation_of(req["a"]), rotation_of(req["b"])
        want = Slerp([0, 1], Rotation.from_quat(np.stack([a.as_quat(), b.as_quat()])))(t)

        def check_slerp(rep, c, req=req, want=want, k=kind_out):
            got = rep["results"]
            return len(got) == len(want) and all(c.rotation(g, want[j], req, rep, k) for j, g in enumerate(got))
        cases.append((req, check_slerp))

        req = {"op": "angle", "a": rep_of(random_rotation(rng), kind_in, rng),
               "b": rep_of(random_rotation(rng), KINDS[int(rng.integers(6))], rng)}
        want = float((rotation_of(req["a"]).inv() * rotation_of(req["b"])).magnitude())

        def check_angle(rep, c, req=req, want=want):
            err = abs(rep["angle"] - want)
            c.max_rad = max(c.max_rad, err)
            if err > TOL_RAD:
                c.fail(req, rep, f"angle off by {err}")
            return err <= TOL_RAD
        cases.append((req, check_angle))

        # The mean of rotations spread up to ~1 rad about a centre: well conditioned (a clear largest
        # eigenvalue), as a mean is meant to be used; scipy's eigh and ours then agree to rounding.
        centre = random_rotation(rng)
        m = int(rng.integers(1, 8))
        rs = [centre * Rotation.from_rotvec(rng.normal(scale=0.4, size=3)) for _ in range(m)]
        req = {"op": "mean", "rotations": [rep_of(r, kind_in if j % 2 else KINDS[int(rng.integers(6))], rng)
                                           for j, r in enumerate(rs)], **out}
        if i % 2:
            req["weights"] = rng.uniform(0.1, 3, size=m).tolist()
        inputs = Rotation.from_quat(np.stack([rotation_of(x).as_quat() for x in req["rotations"]]))
        want = inputs.mean(weights=req.get("weights"))
        cases.append((req, lambda rep, c, req=req, want=want, k=kind_out: c.rotation(rep["result"], want, req, rep, k)))

        # SE(3): X_AC = X_AB · X_BC: R = R1·R2, p = p1 + R1·p2.
        poses = [random_pose(rng) for _ in range(int(rng.integers(1, 5)))]
        req = {"op": "compose", "poses": [{"translation": xyz(p), "rotation": rep_of(r, kind_in, rng)}
                                          for p, r in poses], **out}
        p_want, r_want = np.zeros(3), Rotation.identity()
        for pose in req["poses"]:
            r = rotation_of(pose["rotation"])
            p = [pose["translation"][k] for k in "xyz"]
            p_want = p_want + r_want.apply(p)
            r_want = r_want * r

        def check_pose(rep, c, req=req, p_want=p_want, r_want=r_want, k=kind_out):
            got = rep["pose"]
            return (c.rotation(got["rotation"], r_want, req, rep, k) and
                    c.vector([got["translation"][a] for a in "xyz"], p_want, req, rep))
        cases.append((req, check_pose))

        p, r = random_pose(rng)
        req = {"op": "inverse", "pose": {"translation": xyz(p), "rotation": rep_of(r, kind_in, rng)}, **out}
        r_in = rotation_of(req["pose"]["rotation"])
        cases.append((req, lambda rep, c, req=req, pw=-r_in.inv().apply(p), rw=r_in.inv(), k=kind_out:
                      c.rotation(rep["pose"]["rotation"], rw, req, rep, k) and
                      c.vector([rep["pose"]["translation"][a] for a in "xyz"], pw, req, rep)))

        (pa, ra), (pb, rb) = random_pose(rng), random_pose(rng)
        t = sorted(rng.uniform(0, 1, size=int(rng.integers(1, 4))).tolist()) + [0.0, 1.0]
        req = {"op": "interpolate", "a": {"translation": xyz(pa), "rotation": rep_of(ra, kind_in, rng)},
               "b": {"translation": xyz(pb), "rotation": rep_of(rb, KINDS[int(rng.integers(6))], rng)}, "t": t, **out}
        a, b = rotation_of(req["a"]["rotation"]), rotation_of(req["b"]["rotation"])
        rw = Slerp([0, 1], Rotation.from_quat(np.stack([a.as_quat(), b.as_quat()])))(t)
        pw = [pa + (pb - pa) * x for x in t]

        def check_interp(rep, c, req=req, rw=rw, pw=pw, k=kind_out):
            got = rep["poses"]
            return len(got) == len(pw) and all(
                c.rotation(g["rotation"], rw[j], req, rep, k) and
                c.vector([g["translation"][a] for a in "xyz"], pw[j], req, rep) for j, g in enumerate(got))
        cases.append((req, check_interp))
    return cases


Q = {"quaternion": {"w": 1, "x": 0, "y": 0, "z": 0}}
POSE = {"translation": {"x": 0, "y": 0, "z": 0}, "rotation": Q}
ZERO_Q = {"quaternion": {"w": 0, "x": 0, "y": 0, "z": 0}}
REFLECTION = {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}
SKEW = {"matrix": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}

# (request, text the INVALID_ARGUMENT message must hold: the field it names).
BAD = [
    ({"op": "compose", "rotations": []}, 'field "rotations" must not be empty'),
    ({"op": "compose", "rotations": [Q, ZERO_Q]}, "rotations[1].quaternion: quaternion norm 0"),
    ({"op": "compose", "rotations": [REFLECTION]}, "rotations[0].matrix:"),
    ({"op": "compose", "rotations": [Q] * 4097}, 'field "rotations" holds 4097 items, more than the limit of 4096'),
    ({"op": "compose", "rotations": [Q], "to": "euler"}, "needs a sequence"),
    ({"op": "compose", "rotations": [Q], "sequence": "ZYX"}, "sequence applies only to conversions to euler"),
    ({"op": "inverse", "rotation": SKEW}, "rotation.matrix:"),
    ({"op": "inverse", "rotation": {"euler": {"sequence": "ZZX", "angles": [0, 0, 0]}}}, "rotation.euler:"),
    ({"op": "apply", "rotation": Q, "vectors": []}, 'field "vectors" must not be empty'),
    ({"op": "apply", "rotation": ZERO_Q, "vectors": [[1, 2, 3]]}, "rotation.quaternion:"),
    ({"op": "apply", "rotation": Q, "vectors": [[1, 2, 3]] * 4097}, 'field "vectors" holds 4097 items'),
    ({"op": "slerp", "a": Q, "b": Q, "t": [0.5, 1.5]}, 'field "t[1]" must be in [0, 1], got 1.5'),
    ({"op": "slerp", "a": Q, "b": Q, "t": [-0.25]}, 'field "t[0]" must be in [0, 1], got -0.25'),
    ({"op": "slerp", "a": Q, "b": Q, "t": []}, 'field "t" must not be empty'),
    ({"op": "slerp", "a": Q, "b": ZERO_Q, "t": [0]}, "b.quaternion:"),
    ({"op": "angle", "a": REFLECTION, "b": Q}, "a.matrix:"),
    ({"op": "mean", "rotations": [Q, Q], "weights": [1, -1]}, 'field "weights[1]" must not be negative, got -1'),
    ({"op": "mean", "rotations": [Q, Q], "weights": [0, 0]}, 'field "weights" must not be all zero'),
    ({"op": "mean", "rotations": [Q, Q], "weights": [1]}, 'field "weights" must hold one weight per rotation'),
    ({"op": "mean", "rotations": [Q], "weights": []}, 'field "weights" must not be empty'),
    ({"op": "mean", "rotations": []}, 'field "rotations" must not be empty'),
    ({"op": "compose", "poses": []}, 'field "poses" must not be empty'),
    ({"op": "compose", "poses": [POSE, {"translation": {"x": 0, "y": 0, "z": 0}, "rotation": ZERO_Q}]},
     "poses[1].rotation.quaternion:"),
    ({"op": "inverse", "pose": {"translation": {"x": 0, "y": 0, "z": 0}, "rotation": REFLECTION}},
     "pose.rotation.matrix:"),
    ({"op": "interpolate", "a": POSE, "b": POSE, "t": [2]}, 'field "t[0]" must be in [0, 1], got 2'),
    ({"op": "compose", "poses": [{"translation": {"x": 1e308, "y": 0, "z": 0}, "rotation": Q},
                                 {"translation": {"x": 1e308, "y": 0, "z": 0}, "rotation": Q}]},
     "not finite (the numbers overflowed)"),
]


def run(execute, n_cases=40, seed=16):
    """Runs every case through execute(list of request dicts) -> list of reply dicts. Returns the
    Checker (passed count, failures, max errors)."""
    rng = np.random.default_rng(seed)
    cases = make_cases(n_cases, rng)
    checker = Checker()
    requests = [req for req, _ in cases] + [req for req, _ in BAD]
    replies = execute(requests)
    if len(replies) != len(requests):
        checker.failures.append(f"{len(replies)} replies for {len(requests)} requests")
        return checker
    for (req, check), reply in zip(cases, replies):
        if not reply.get("ok"):
            checker.fail(req, reply, "not ok")
        elif check(reply, checker):
            checker.passed += 1
    for (req, needle), reply in zip(BAD, replies[len(cases):]):
        error = reply.get("error", {})
        if reply.get("ok") is not False or error.get("code") != "INVALID_ARGUMENT" or needle not in error.get("message", ""):
            checker.fail(req if len(json.dumps(req)) < 400 else {"op": req["op"], "...": "large"}, reply,
                         f"want INVALID_ARGUMENT holding {needle!r}")
        else:
            checker.passed += 1
    return checker


def command_executor(command):
    def execute(requests):
        lines = "".join(json.dumps(r) + "\n" for r in requests)
        done = subprocess.run(command, input=lines, capture_output=True, text=True, timeout=300)
        if done.returncode != 0:
            raise SystemExit(f"{command} exited {done.returncode}: {done.stderr}")
        return [json.loads(line) for line in done.stdout.splitlines()]
    return execute


def main(argv):
    n_cases, seed = 40, 16
    if "--" not in argv:
        raise SystemExit(__doc__)
    split = argv.index("--")
    opts, command = argv[:split], argv[split + 1:]
    for i, a in enumerate(opts):
        if a == "--cases":
            n_cases = int(opts[i + 1])
        if a == "--seed":
            seed = int(opts[i + 1])
    c = run(command_executor(command), n_cases, seed)
    for f in c.failures[:20]:
        print("FAIL:", f)
    print(f"max rotation error {c.max_rad:.3g} rad, max vector error {c.max_rel:.3g} (relative)")
    print(f"{c.passed} passed, {len(c.failures)} failed")
    return 0 if not c.failures else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
