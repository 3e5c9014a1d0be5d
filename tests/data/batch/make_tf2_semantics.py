#!/usr/bin/env python3
# Writes tf2_semantics.in.jsonl and tf2_semantics.expected.jsonl (run from this directory).
# Generates tf2_semantics.in.jsonl / .expected.jsonl from hand-written pairs (kept only to align them;
# every expected line below is written by hand from docs/tf2_semantics.md, not captured).
h = "0.7071067811865476"
pairs = [
# --- interpolation table (docs/tf2_semantics.md, "Interpolation example"): a->b identity @1, t=(2,4,-6) yaw 90 @3
('{"op":"set","parent":"a","child":"b","stamp":1,"id":1}', '{"ok":true,"id":1}'),
('{"op":"set","parent":"a","child":"b","stamp":3,"translation":{"x":2,"y":4,"z":-6},"rotation":{"w":%s,"x":0,"y":0,"z":%s}}' % (h, h), '{"ok":true}'),
('{"op":"frames"}', '{"ok":true,"frames":[{"name":"b","parent":"a","static":false,"latest_stamp":3.0}]}'),
# L(a,b,2) = (1,2,-3), yaw 45: (w,z) = (cos 22.5, sin 22.5)
('{"op":"lookup","target":"a","source":"b","time":2}',
 '{"ok":true,"stamp":2.0,"translation":{"x":1.0,"y":2.0,"z":-3.0},"rotation":{"w":0.9238795325112867,"x":0.0,"y":0.0,"z":0.3826834323650898}}'),
# L(b,a,2) = -R(-45)(1,2,-3) = (-3/sqrt2, -1/sqrt2, 3)
('{"op":"lookup","target":"b","source":"a","time":2}',
 '{"ok":true,"stamp":2.0,"translation":{"x":-2.1213203435596424,"y":-0.7071067811865475,"z":3.0},"rotation":{"w":0.9238795325112867,"x":0.0,"y":0.0,"z":-0.3826834323650898}}'),
# L(a,b,0): latest, stamp 3
('{"op":"lookup","target":"a","source":"b"}',
 '{"ok":true,"stamp":3.0,"translation":{"x":2.0,"y":4.0,"z":-6.0},"rotation":{"w":0.7071067811865476,"x":0.0,"y":0.0,"z":0.7071067811865476}}'),
# --- a bad line and a blank line mid-stream: error replies, and the stream goes on
('this line is not JSON', '{"ok":false,"error":{"code":"PARSE","message":"not valid JSON: *"}}'),
('', '{"ok":false,"error":{"code":"PARSE","message":"empty line: every line must hold one JSON request object"}}'),
('{"op":"lookup","target":"a","source":"b","time":2,"id":"after-bad"}',
 '{"ok":true,"id":"after-bad","stamp":2.0,"translation":{"x":1.0,"y":2.0,"z":-3.0},"rotation":{"w":0.9238795325112867,"x":0.0,"y":0.0,"z":0.3826834323650898}}'),
# --- extrapolation and lookup errors, tf2 texts
('{"op":"lookup","target":"a","source":"b","time":4}',
 '{"ok":false,"error":{"code":"EXTRAPOLATION","message":"Lookup would require extrapolation into the future.  Requested time 4.000000 but the latest data is at time 3.000000, when looking up transform from frame [b] to frame [a]","detail":"future"}}'),
('{"op":"lookup","target":"a","source":"b","time":0.5}',
 '{"ok":false,"error":{"code":"EXTRAPOLATION","message":"Lookup would require extrapolation into the past.  Requested time 0.500000 but the earliest data is at time 1.000000, when looking up transform from frame [b] to frame [a]","detail":"past"}}'),
('{"op":"lookup","target":"a","source":"nope"}',
 '{"ok":false,"error":{"code":"LOOKUP","message":"\\"nope\\" passed to lookupTransform argument source_frame does not exist. "}}'),
('{"op":"set","parent":"x","child":"y","stamp":1,"translation":{"x":0,"y":0,"z":1}}', '{"ok":true}'),
('{"op":"lookup","target":"a","source":"y","time":1}',
 '{"ok":false,"error":{"code":"CONNECTIVITY","message":"Could not find a connection between \'a\' and \'y\' because they are not part of the same tree.Tf has two or more unconnected trees."}}'),
('{"op":"lookup","target":"x","source":"y","time":2}',
 '{"ok":false,"error":{"code":"EXTRAPOLATION","message":"Lookup would require extrapolation at time 2.000000, but only time 1.000000 is in the buffer, when looking up transform from frame [y] to frame [x]","detail":"no_data"}}'),
# --- reparenting (docs/tf2_semantics.md, "Re-parenting example"): no interpolation across the change of parent
('{"op":"set","parent":"w","child":"pa","static":true}', '{"ok":true}'),
('{"op":"set","parent":"w","child":"pb","static":true,"translation":{"x":10,"y":0,"z":0}}', '{"ok":true}'),
('{"op":"set","parent":"pa","child":"c","stamp":1,"translation":{"x":1,"y":0,"z":0}}', '{"ok":true}'),
('{"op":"set","parent":"pa","child":"c","stamp":2,"translation":{"x":2,"y":0,"z":0}}', '{"ok":true}'),
('{"op":"set","parent":"pb","child":"c","stamp":3,"translation":{"x":3,"y":0,"z":0}}', '{"ok":true}'),
('{"op":"set","parent":"pb","child":"c","stamp":4,"translation":{"x":4,"y":0,"z":0}}', '{"ok":true}'),
('{"op":"lookup","target":"w","source":"c","time":1.5}',
 '{"ok":true,"stamp":1.5,"translation":{"x":1.5,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
('{"op":"lookup","target":"w","source":"c","time":2.5}',
 '{"ok":true,"stamp":2.5,"translation":{"x":2.0,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
('{"op":"lookup","target":"w","source":"c","time":3.5}',
 '{"ok":true,"stamp":3.5,"translation":{"x":13.5,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
('{"op":"lookup","target":"w","source":"c","time":0}',
 '{"ok":true,"stamp":4.0,"translation":{"x":14.0,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
('{"op":"frames","id":"f2"}',
 '{"ok":true,"id":"f2","frames":[{"name":"b","parent":"a","static":false,"latest_stamp":3.0},{"name":"c","parent":"pb","static":false,"latest_stamp":4.0},{"name":"pa","parent":"w","static":true,"latest_stamp":0.0},{"name":"pb","parent":"w","static":true,"latest_stamp":0.0},{"name":"y","parent":"x","static":false,"latest_stamp":1.0}]}'),
]
# --- time travel (docs/tf2_semantics.md, "Time travel"): world->robot at x = t, t = 1..10
for t in range(1, 11):
    pairs.append(('{"op":"set","parent":"world","child":"robot","stamp":%d,"translation":{"x":%d,"y":0,"z":0}}' % (t, t), '{"ok":true}'))
pairs += [
('{"op":"lookup","target":"robot","target_time":5,"source":"robot","source_time":3,"fixed":"world"}',
 '{"ok":true,"stamp":5.0,"translation":{"x":-2.0,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
('{"op":"lookup","target":"robot","source":"robot","source_time":3,"fixed":"world"}',
 '{"ok":true,"stamp":10.0,"translation":{"x":-7.0,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
('{"op":"lookup","target":"robot","target_time":5,"source":"robot","source_time":30,"fixed":"world"}',
 '{"ok":false,"error":{"code":"EXTRAPOLATION","message":"Lookup would require extrapolation into the future.  Requested time 30.000000 but the latest data is at time 10.000000, when looking up transform from frame [robot] to frame [world]","detail":"future"}}'),
('{"op":"lookup","target":"robot","source":"robot","source_time":3}',
 '{"ok":false,"error":{"code":"PARSE","message":"missing field \\"fixed\\": a time-travel query (with \\"target_time\\" or \\"source_time\\") needs it"}}'),
# --- can_transform: possible, or not with the lookup's reason; never an error reply
('{"op":"can_transform","target":"a","source":"b","time":2}', '{"ok":true,"possible":true}'),
('{"op":"can_transform","target":"a","source":"nope","time":0}',
 '{"ok":true,"possible":false,"reason":"Invalid frame ID \\"nope\\" passed to canTransform argument source_frame - frame does not exist","reason_code":"LOOKUP"}'),
('{"op":"can_transform","target":"a","source":"b","time":4}',
 '{"ok":true,"possible":false,"reason":"Lookup would require extrapolation into the future.  Requested time 4.000000 but the latest data is at time 3.000000, when looking up transform from frame [b] to frame [a]","reason_code":"EXTRAPOLATION","reason_detail":"future"}'),
('{"op":"can_transform","target":"zz","source":"zz"}', '{"ok":true,"possible":true}'),
# --- transform_point (docs/tf2_semantics.md, "doTransform"): 180 deg about x, t=(10,20,30): (1,2,3) -> (11,18,27)
('{"op":"set","parent":"t","child":"s","stamp":2,"translation":{"x":10,"y":20,"z":30},"rotation":{"w":0,"x":1,"y":0,"z":0}}', '{"ok":true}'),
('{"op":"transform_point","target":"t","source":"s","time":0,"point":{"x":1,"y":2,"z":3}}',
 '{"ok":true,"stamp":2.0,"point":{"x":11.0,"y":18.0,"z":27.0}}'),
('{"op":"transform_point","target":"t","source":"nope","point":{"x":1,"y":2,"z":3}}',
 '{"ok":false,"error":{"code":"LOOKUP","message":"\\"nope\\" passed to lookupTransform argument source_frame does not exist. "}}'),
# pose: u->v yaw 90 at (1,0,0); pose of Q in v at (1,0,0), identity -> in u: (0,1,0)+(1,0,0) = (1,1,0), yaw 90
('{"op":"set","parent":"u","child":"v","stamp":1,"translation":{"x":1,"y":0,"z":0},"rotation":{"w":%s,"x":0,"y":0,"z":%s}}' % (h, h), '{"ok":true}'),
('{"op":"transform_pose","target":"u","source":"v","time":1,"pose":{"position":{"x":1,"y":0,"z":0},"orientation":{"w":1,"x":0,"y":0,"z":0}}}',
 '{"ok":true,"stamp":1.0,"pose":{"position":{"x":1.0,"y":1.0,"z":0.0},"orientation":{"w":0.7071067811865476,"x":0.0,"y":0.0,"z":0.7071067811865476}}}'),
('{"op":"transform_pose","target":"u","source":"v","pose":{"position":{"x":1,"y":0,"z":0},"orientation":{"w":0,"x":0,"y":0,"z":0}}}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"pose.orientation: *"}}'),
# --- set validation
('{"op":"set","parent":"a","child":"a","stamp":5}', '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"*"}}'),
('{"op":"set","parent":"a","child":"q","rotation":{"w":0,"x":0,"y":0,"z":0}}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"rotation: *"}}'),
# ROS 2 stores any non-zero quaternion normalised: (w,x,y,z) = (4,1,2,3)/sqrt(30)
('{"op":"set","parent":"a","child":"q","stamp":1,"rotation":{"w":4,"x":1,"y":2,"z":3}}', '{"ok":true}'),
('{"op":"lookup","target":"a","source":"q","time":1}',
 '{"ok":true,"stamp":1.0,"translation":{"x":0.0,"y":0.0,"z":0.0},"rotation":{"w":0.7302967433402214,"x":0.18257418583505536,"y":0.3651483716701107,"z":0.5477225575051661}}'),
# --- convert
# setRPY(0.1,0.2,0.3) by the half-angle formula: (0.983347, 0.034271, 0.106021, 0.143572)
('{"op":"convert","from":{"rpy":{"roll":0.1,"pitch":0.2,"yaw":0.3}},"to":"quaternion"}',
 '{"ok":true,"result":{"quaternion":{"w":0.9833474432563558,"x":0.034270798550482096,"y":0.10602051106179562,"z":0.1435721750273919}}}'),
# 90 deg about y is ZYX (0, 90, 0) at the lock
('{"op":"convert","from":{"quaternion":{"w":%s,"x":0,"y":%s,"z":0}},"to":"euler","sequence":"ZYX","degrees":true}' % (h, h),
 '{"ok":true,"result":{"euler":{"sequence":"ZYX","angles":[0.0,90.0,0.0],"degrees":true}},"gimbal_lock":true}'),
# Rx(90): axis x, angle pi/2
('{"op":"convert","from":{"matrix":[[1,0,0],[0,0,-1],[0,1,0]]},"to":"axis_angle"}',
 '{"ok":true,"result":{"axis_angle":{"axis":[1.0,0.0,0.0],"angle":1.5707963267948966,"degrees":false}}}'),
('{"op":"convert","from":{"axis_angle":{"axis":[0,0,2],"angle":120,"degrees":true}},"to":"rotation_vector"}',
 '{"ok":true,"result":{"rotation_vector":[0.0,0.0,2.0943951023931953]}}'),
# extrinsic xyz (90, 0, 45) = Rz(45) Rx(90) = rpy (90, 0, 45)
('{"op":"convert","from":{"euler":{"sequence":"xyz","angles":[90,0,45],"degrees":true}},"to":"rpy","degrees":true}',
 '{"ok":true,"result":{"rpy":{"roll":90.0,"pitch":0.0,"yaw":45.0,"degrees":true}}}'),
('{"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"matrix"}',
 '{"ok":true,"result":{"matrix":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]}}'),
('{"op":"convert","from":{"rpy":{"roll":0.1,"pitch":0.2,"yaw":0.3}},"to":"euler","sequence":"xyz"}',
 '{"ok":true,"result":{"euler":{"sequence":"xyz","angles":[0.1,0.2,0.3],"degrees":false}}}'),
('{"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"euler"}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"a conversion to euler needs a sequence, e.g. \\"ZYX\\""}}'),
('{"op":"convert","from":{"quaternion":{"w":0,"x":0,"y":0,"z":0}},"to":"matrix"}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"from.quaternion: *"}}'),
('{"op":"convert","from":{"euler":{"sequence":"ZZX","angles":[0,0,0]}},"to":"matrix"}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"from.euler: *"}}'),
('{"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"quat"}',
 '{"ok":false,"error":{"code":"PARSE","message":"field \\"to\\" must be one of quaternion, matrix, euler, rpy, axis_angle, rotation_vector; got \\"quat\\""}}'),
# --- grammar errors name the field; the id is echoed even then
('{"op":"lookpu","id":5}',
 '{"ok":false,"id":5,"error":{"code":"PARSE","message":"unknown op \\"lookpu\\"; expected set, lookup, can_transform, transform_point, transform_pose, frames, convert, compose, inverse, apply, slerp, angle, mean or interpolate"}}'),
('{"op":"lookup","target":"a","source":"b","tme":1}',
 '{"ok":false,"error":{"code":"PARSE","message":"unknown field \\"tme\\" in lookup request"}}'),
('{"op":"set","parent":"a","child":"b","stamp":"1"}',
 '{"ok":false,"error":{"code":"PARSE","message":"field \\"stamp\\" must be a number, got string"}}'),
('{"op":"set","parent":"a","child":"b","translation":{"x":1,"y":2}}',
 '{"ok":false,"error":{"code":"PARSE","message":"missing field \\"translation.z\\""}}'),
('{"op":"lookup","target":"a","target":"b","source":"c"}',
 '{"ok":false,"error":{"code":"PARSE","message":"duplicate field \\"target\\""}}'),
('{"op":"lookup","target":"a","source":"b","time":1e300}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"field \\"time\\" is out of range: 1e+300 s (times are seconds since 1970, at most 9.2e9 in magnitude)"}}'),
('{"op":"lookup","target":"a","source":"b","time":-1}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"field \\"time\\" must not be negative, got -1.000000 s"}}'),
('[1,2,3]', '{"ok":false,"error":{"code":"PARSE","message":"a request must be a JSON object, got array"}}'),
('{"op":"frames","id":true}', '{"ok":false,"error":{"code":"PARSE","message":"field \\"id\\" must be a string or a number, got boolean"}}'),
# issue 11 §5: a stamp past the wire's int32 seconds is refused as the service refuses it (it
# used to wrap to 1.25 s on the wire); a big integer id comes back byte for byte; a name holding
# Unicode whitespace (U+00A0) is refused, named with the bad bytes escaped
('{"op":"set","parent":"w","child":"far","stamp":4294967297.25,"id":123456789012345678901234567890}',
 '{"ok":false,"id":123456789012345678901234567890,"error":{"code":"INVALID_ARGUMENT","message":"field \\"stamp\\" is outside the range the DDS wire carries: 4294967297.250000 s is not in [-2147483648, 2147483648) s (int32 seconds, as ROS 2 stamps)"}}'),
('{"op":"set","parent":"w","child":"a\u00a0b","static":true}',
 '{"ok":false,"error":{"code":"INVALID_ARGUMENT","message":"child frame name \\"a\\\\xC2\\\\xA0b\\" is invalid: frame names must not contain whitespace (U+00A0 at byte 1)"}}'),
# the stream still answers at the end
('{"op":"lookup","target":"w","source":"c"}',
 '{"ok":true,"stamp":4.0,"translation":{"x":14.0,"y":0.0,"z":0.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}'),
]
import json
with open("tf2_semantics.in.jsonl", "w") as f:
    for i, _ in pairs: f.write(i + "\n")
with open("tf2_semantics.expected.jsonl", "w") as f:
    for _, e in pairs:
        json.loads(e)  # the expected lines must be valid JSON
        f.write(e + "\n")
print(len(pairs))
