import time

import numpy as np


def eulerrot(angles_deg):
    rx, ry, rz = np.radians(angles_deg)
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rot_z @ rot_y @ rot_x


def frame(position, rotation):
    f = np.eye(4)
    f[:3, :3] = rotation
    f[:3, 3] = position
    return f


start = time.perf_counter()
f = frame([0, 0, 0], eulerrot([0, 0, 0]))
for _ in range(100000):
    f = f @ frame([0.001, 0, 0], eulerrot([0.01, 0.02, 0.03]))
print(time.perf_counter() - start)
