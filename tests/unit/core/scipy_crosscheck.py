"""Cross-check for rotation_test.cc: evaluates scipy's Rotation.from_euler on the test's inputs.

Usage: scipy_crosscheck.py IN OUT. Each IN line: "seq a1 a2 a3 b1 b2 b3" (radians, scipy sequence
spelling). OUT starts with the scipy version, then per line: the 9 entries (row-major) of
from_euler(seq, a), the 9 of from_euler(seq, b), then as_quat() (x, y, z, w) and as_rotvec() of
from_euler(seq, a).
Only from_euler is used: scipy < 1.11 extracts Euler angles with arccos, which is less accurate at
gimbal lock than what is under test, so angles are compared through the rotation they build.
"""
import sys

import scipy
from scipy.spatial.transform import Rotation


def main(in_path, out_path):
    out = [scipy.__version__]
    with open(in_path) as f:
        for line in f:
            fields = line.split()
            if not fields:
                continue
            seq = fields[0]
            a = [float(v) for v in fields[1:4]]
            b = [float(v) for v in fields[4:7]]
            ra = Rotation.from_euler(seq, a)
            rb = Rotation.from_euler(seq, b)
            values = list(ra.as_matrix().ravel()) + list(rb.as_matrix().ravel()) + list(ra.as_quat()) + list(ra.as_rotvec())
            out.append(" ".join(repr(float(v)) for v in values))
    with open(out_path, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
