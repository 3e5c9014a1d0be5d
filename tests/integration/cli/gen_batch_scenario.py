#!/usr/bin/env python3
"""Generates the "same answers as local" scenario: JSON-lines requests of docs/batch.md.

Deterministic (seeded); standard library only. Usage: gen_batch_scenario.py [COUNT] [SEED] > scenario.jsonl

The tree (frames: w world, m map, o odom, b base, l laser, c camera, k dock; a second tree r → s):
    world ─static─ map ─dyn─ odom ─dyn─ base ─static─ {laser, camera}
                    └─dyn─ dock                  island ─dyn─ satellite
Sets arrive at increasing, jittered stamps (base at ~10 Hz, odom and dock slower), so with the default
10 s cache lookups cover interpolation, latest, time travel and extrapolation into the past (pruned
data), the future and no data. Every error code a batch can give appears: LOOKUP, CONNECTIVITY,
EXTRAPOLATION (past/future/no_data), INVALID_ARGUMENT and PARSE. (TIMEOUT cannot: a batch has no
waiting op, so neither side can produce it.) `frames` requests are included: their replies carry
name, parent, static and latest_stamp, which are equal on both sides because the remote server is
fresh on a private domain and sees exactly the scenario's sets (a transport-set authority is not part
of the reply).
"""
import json
import math
import random
import sys

COUNT = int(sys.argv[1]) if len(sys.argv) > 1 else 1500
SEED = int(sys.argv[2]) if len(sys.argv) > 2 else 20261214
rng = random.Random(SEED)
out = []


def r6(x):
    return round(x, 6)


def quat():
    # A random unit quaternion, sometimes left slightly unnormalised (Execute normalises).
    a, b, c, d = (rng.gauss(0, 1) for _ in range(4))
    n = math.sqrt(a * a + b * b + c * c + d * d)
    scale = 1.0 if rng.random() < 0.8 else rng.uniform(0.5, 2.0)
    return {"w": r6(a / n * scale), "x": r6(b / n * scale), "y": r6(c / n * scale), "z": r6(d / n * scale)}


def xyz(spread=3.0):
    return {"x": r6(rng.uniform(-spread, spread)), "y": r6(rng.uniform(-spread, spread)),
            "z": r6(rng.uniform(-spread / 3, spread / 3))}


def emit(obj):
    if rng.random() < 0.1:
        obj = dict(obj, id=len(out) if rng.random() < 0.5 else "r%d" % len(out))
    out.append(json.dumps(obj, separators=(",", ":")))


def set_tf(parent, child, stamp, static=False):
    emit({"op": "set", "parent": parent, "child": child, "stamp": stamp, "static": static,
          "translation": xyz(), "rotation": quat()})


T0 = 1700000000.0
FRAMES = ["world", "map", "odom", "base", "laser", "camera", "dock"]
PAIRS_TREE = [(a, b) for a in FRAMES for b in FRAMES if a != b]
EULER = ["ZYX", "XYZ", "zyx", "xyz", "ZXZ", "XYX", "yzy", "zxz", "YXZ", "xzy"]
KINDS = ["quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector"]

set_tf("world", "map", 0, static=True)
set_tf("base", "laser", 0, static=True)
set_tf("base", "camera", 0, static=True)
t = T0
latest = {}  # child -> latest stamp


def query_time(kind):
    now = latest.get("base", T0)
    if kind == "interp":
        return r6(rng.uniform(max(T0, now - 8.0), now))
    if kind == "past":
        return r6(rng.uniform(T0 - 100, now - 11.0)) if now - T0 > 11 else r6(T0 - 5)
    if kind == "future":
        return r6(now + rng.uniform(0.5, 50))
    return 0


def convert():
    if rng.random() < 0.08:
        # Gimbal lock on the output side: pitch ±90° read back as RPY or as ZYX Euler angles.
        emit({"op": "convert", "from": {"rpy": {"roll": r6(rng.uniform(-90, 90)), "pitch": rng.choice([90, -90]),
                                                "yaw": r6(rng.uniform(-90, 90)), "degrees": True}},
              "to": rng.choice(["rpy", "euler"]), **({"sequence": "ZYX"} if rng.random() < 0.5 else {})})
        return
    frm_kind = rng.choice(["quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector"])
    degrees = rng.random() < 0.5
    unit = 180 / math.pi if degrees else 1.0
    if frm_kind == "quaternion":
        frm = {"quaternion": quat()}
    elif frm_kind == "matrix":
        # An exact matrix from a quaternion (rounded entries would not be orthonormal).
        q = quat()
        n = math.sqrt(sum(v * v for v in q.values()))
        w, x, y, z = (q[k] / n for k in "wxyz")
        m = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
             [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
             [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
        frm = {"matrix": m}
    elif frm_kind == "euler":
        seq = rng.choice(EULER)
        angles = [r6(rng.uniform(-math.pi, math.pi) * unit) for _ in range(3)]
        if rng.random() < 0.1:
            angles[1] = r6(math.pi / 2 * unit)  # gimbal lock
        frm = {"euler": {"sequence": seq, "angles": angles, "degrees": degrees}}
    elif frm_kind == "rpy":
        frm = {"rpy": {"roll": r6(rng.uniform(-3, 3) * unit), "pitch": r6(rng.uniform(-1.5, 1.5) * unit),
                       "yaw": r6(rng.uniform(-3, 3) * unit), "degrees": degrees}}
    elif frm_kind == "axis_angle":
        frm = {"axis_angle": {"axis": [r6(rng.uniform(-1, 1)) for _ in range(3)],
                              "angle": r6(rng.uniform(-3, 3) * unit), "degrees": degrees}}
    else:
        frm = {"rotation_vector": [r6(rng.uniform(-2, 2)) for _ in range(3)]}
    to = rng.choice(KINDS)
    req = {"op": "convert", "from": frm, "to": to}
    if to == "euler":
        req["sequence"] = rng.choice(EULER)
    if to in ("euler", "rpy", "axis_angle") and rng.random() < 0.5:
        req["degrees"] = True
    emit(req)


def bad():
    choice = rng.randrange(12)
    if choice == 0:
        out.append("this line is not JSON")
    elif choice == 1:
        out.append("")
    elif choice == 2:
        emit({"op": "teleport", "target": "map", "source": "base"})
    elif choice == 3:
        emit({"op": "lookup", "target": "map"})
    elif choice == 4:
        emit({"op": "lookup", "target": "map", "source": 7})
    elif choice == 5:
        emit({"op": "lookup", "target": "map", "source": "base", "time": -1})  # INVALID_ARGUMENT
    elif choice == 6:
        emit({"op": "set", "parent": "map", "child": "bad", "stamp": t,
              "rotation": {"w": 0, "x": 0, "y": 0, "z": 0}})  # zero quaternion
    elif choice == 7:
        emit({"op": "lookup", "target": "map", "source": "no such frame", "time": 0})
    elif choice == 8:
        emit({"op": "convert", "from": {"euler": {"sequence": "XXY", "angles": [1, 2, 3]}}, "to": "matrix"})
    elif choice == 9:
        emit({"op": "set", "parent": "map", "child": "map", "stamp": t})
    elif choice == 10:
        out.append('{"op":"frames","op":"frames"}')
    else:
        emit({"op": "convert", "from": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}, "to": "rpy"})


step = 0
while len(out) < COUNT:
    step += 1
    t = r6(t + 0.1 + rng.uniform(-0.03, 0.03))
    set_tf("odom", "base", t)
    latest["base"] = t
    if step % 4 == 1:
        set_tf("map", "odom", r6(t - rng.uniform(0, 0.05)))
    if step % 7 == 3:
        set_tf("map", "dock", t)
    if step % 9 == 5:
        set_tf("island", "satellite", t)
    for _ in range(rng.randrange(1, 5)):
        r = rng.random()
        a, b = rng.choice(PAIRS_TREE)
        kind = rng.choice(["interp", "interp", "latest", "past", "future"])
        if r < 0.30:
            emit({"op": "lookup", "target": a, "source": b, "time": query_time(kind)})
        elif r < 0.38:
            req = {"op": "lookup", "target": a, "target_time": query_time("interp"), "source": b,
                   "source_time": query_time(rng.choice(["interp", "latest"])), "fixed": rng.choice(["map", "world", "odom"])}
            emit(req)
        elif r < 0.48:
            emit({"op": "can_transform", "target": a, "source": b, "time": query_time(kind)})
        elif r < 0.58:
            emit({"op": "transform_point", "target": a, "source": b, "time": query_time(kind), "point": xyz()})
        elif r < 0.64:
            emit({"op": "transform_pose", "target": a, "source": b, "time": query_time(kind),
                  "pose": {"position": xyz(), "orientation": quat()}})
        elif r < 0.70:
            emit({"op": "lookup", "target": rng.choice(FRAMES), "source": rng.choice(["island", "satellite"]),
                  "time": 0})  # CONNECTIVITY (or no data before the island exists)
        elif r < 0.84:
            convert()
        elif r < 0.97:
            bad()
        else:
            emit({"op": "frames"})

sys.stdout.write("\n".join(out[:max(COUNT, len(out))]) + "\n")
