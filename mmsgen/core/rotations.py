"""Rotations and unit quaternions as numbers: the state's orientation (w, x, y, z), the Hamilton
product, and rotations about an axis (Rodrigues). Used where the tool handles states numerically
(initial states, linearisation, plots, the choice of the partition); the symbolic derivation has
its own in :mod:`mmsgen.derivation.spatial`, and the numeric reference its own again, so that neither checks
itself."""
from __future__ import annotations

import math

import numpy as np


def hat(a) -> np.ndarray:
    """The cross-product matrix: hat(a) b = a x b."""
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]], dtype=np.result_type(a, float))


def axis_rot(a, angle) -> np.ndarray:
    """Rotation by ``angle`` about the unit axis ``a`` (complex angles allowed, for complex steps)."""
    a = np.asarray(a, dtype=complex if np.iscomplexobj(angle) else float)
    A = hat(a)
    return np.eye(3) + np.sin(angle) * A + (1 - np.cos(angle)) * (A @ A)


def quat_mul(a, b):
    """Hamilton product of quaternions (w, x, y, z), or of stacks of them along the last axis."""
    a, b = np.asarray(a), np.asarray(b)
    w1, x1, y1, z1 = (a[..., i] for i in range(4))
    w2, x2, y2, z2 = (b[..., i] for i in range(4))
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def quat_to_R(q) -> np.ndarray:
    """The rotation of a quaternion (normalised first): columns are the body's axes in the ground."""
    q = np.asarray(q, float)
    w, x, y, z = q / math.sqrt(float(np.dot(q, q)))
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rotation_to_quat(R) -> np.ndarray:
    """The unit quaternion of a rotation matrix, scalar part >= 0 (Shepperd's branches)."""
    R = np.asarray(R, float)
    tr = np.trace(R)
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    quat = np.array(q)
    return quat / np.linalg.norm(quat) * (1 if quat[0] >= 0 else -1)


def vector(v) -> np.ndarray:
    """A model's axis (three SymPy numbers) as floats."""
    return np.array([float(c) for c in v])


def frame_rotation(frame_from, frame_to) -> np.ndarray:
    """The rotation taking the (up, forward) axes of ``frame_from`` onto those of ``frame_to``."""
    def basis(f):
        u, fw = vector(f.up), vector(f.forward)
        return np.column_stack([u, fw, np.cross(u, fw)])
    return basis(frame_to) @ basis(frame_from).T
