"""Frame algebra shared by every package: rotations, the left/right mirror, wrench transforms.

The frames themselves (lab, stroke plane, wing, sensor, body) and every sign convention are
defined once, in ``docs/frames.md``. Naming: ``R_a_to_b`` is the matrix whose columns are frame a's axes
written in frame b, so ``v_b = R_a_to_b @ v_a``.

A wrench is a length-6 array ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m, expressed in one
frame and taken about one point; arrays of wrenches carry time as the leading axis, shape
``(T, 6)``. The force model lays such arrays out component by component in memory
(:func:`empty_columns`, :func:`empty_matrices`): the same shapes and values, only faster to
work on column by column.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "LEVI_CIVITA",
    "MIRROR_Y",
    "rot_x",
    "rot_y",
    "rot_z",
    "axis_angle_to_matrix",
    "mirror_vector",
    "mirror_pseudovector",
    "mirror_wrench",
    "rotate_wrench",
    "shift_wrench",
    "quat_to_matrix",
    "euler_to_quat",
    "quat_to_euler",
    "cross",
    "empty_columns",
    "empty_matrices",
    "by_columns",
]

#: Reflection through the stroke plane's x–z plane (the body's plane of symmetry): it maps the
#: right wing onto the left. det = -1, so pseudovectors (torque, angular velocity) map as
#: ``det(M) M v = -M v``.
MIRROR_Y = np.diag([1.0, -1.0, 1.0])


def _stack(c, s, axis: int) -> np.ndarray:
    c = np.asarray(c, dtype=float)
    s = np.asarray(s, dtype=float)
    R = np.zeros(c.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle_rad) -> np.ndarray:
    """Right-handed rotation by ``angle_rad`` about x; shape ``angle.shape + (3, 3)``."""
    a = np.asarray(angle_rad, dtype=float)
    return _stack(np.cos(a), np.sin(a), 0)


def rot_y(angle_rad) -> np.ndarray:
    """Right-handed rotation by ``angle_rad`` about y; shape ``angle.shape + (3, 3)``."""
    a = np.asarray(angle_rad, dtype=float)
    return _stack(np.cos(a), np.sin(a), 1)


def rot_z(angle_rad) -> np.ndarray:
    """Right-handed rotation by ``angle_rad`` about z; shape ``angle.shape + (3, 3)``."""
    a = np.asarray(angle_rad, dtype=float)
    return _stack(np.cos(a), np.sin(a), 2)


def axis_angle_to_matrix(rotvec) -> np.ndarray:
    """Rodrigues' formula for rotation vectors of shape ``(..., 3)`` (angle = norm, rad)."""
    v = np.asarray(rotvec, dtype=float)
    theta = np.linalg.norm(v, axis=-1)
    safe = np.where(theta > 0, theta, 1.0)
    k = v / safe[..., None]
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    s = np.sin(theta)[..., None, None]
    c = (1.0 - np.cos(theta))[..., None, None]
    return np.eye(3) + s * K + c * (K @ K)


def mirror_vector(v) -> np.ndarray:
    """Mirror polar vectors (position, velocity, force) of shape ``(..., 3)``."""
    return np.asarray(v, dtype=float) @ MIRROR_Y.T


def mirror_pseudovector(v) -> np.ndarray:
    """Mirror pseudovectors (torque, angular velocity): ``τ' = det(M) M τ``."""
    return -mirror_vector(v)


def mirror_wrench(w) -> np.ndarray:
    """Mirror wrenches of shape ``(..., 6)`` about a point on the mirror plane."""
    # M is diagonal: the mirror of a wrench is a sign per component, (M f, −M τ) =
    # (f_x, −f_y, f_z, −τ_x, τ_y, −τ_z): a copy with every second entry negated (a product with
    # the (6,) signs broadcast costs ~3x on (T, 6) rows; the same numbers bit for bit).
    out = np.array(w, dtype=float)
    odd = out[..., 1::2]
    np.negative(odd, out=odd)
    return out


def rotate_wrench(R_a_to_b, wrench_a) -> np.ndarray:
    """Express wrenches ``(..., 6)`` given in frame a in frame b (same point).

    ``R_a_to_b`` has shape ``(3, 3)`` or ``(..., 3, 3)`` broadcasting against the wrenches.
    """
    R = np.asarray(R_a_to_b, dtype=float)
    w = np.asarray(wrench_a, dtype=float)
    f = np.einsum("...ij,...j->...i", R, w[..., :3])
    t = np.einsum("...ij,...j->...i", R, w[..., 3:])
    return np.concatenate([f, t], axis=-1)


def shift_wrench(wrench, r_new_to_old) -> np.ndarray:
    """Move the reference point of wrenches ``(..., 6)``: ``τ_new = τ_old + r × F``.

    ``r_new_to_old`` (m, ``(..., 3)``, same frame as the wrench) points from the new reference
    point to the old one.
    """
    w = np.asarray(wrench, dtype=float)
    r = np.asarray(r_new_to_old, dtype=float)
    f = w[..., :3]
    t = w[..., 3:] + np.cross(np.broadcast_to(r, f.shape), f)
    return np.concatenate([np.broadcast_to(f, t.shape), t], axis=-1)


# -- attitude of a free body (free flight, docs/flight.md) ------------------------------------
def quat_to_matrix(q) -> np.ndarray:
    """(…,3,3) ``R_body_to_earth`` of unit quaternions (…,4) ``(w, x, y, z)`` (normalised here)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def euler_to_quat(phi, theta, psi) -> np.ndarray:
    """(…,4) quaternion of the aircraft Euler angles (yaw ψ, then pitch θ, then roll φ) [rad]."""
    cr, sr = np.cos(0.5 * np.asarray(phi)), np.sin(0.5 * np.asarray(phi))
    cp, sp = np.cos(0.5 * np.asarray(theta)), np.sin(0.5 * np.asarray(theta))
    cy, sy = np.cos(0.5 * np.asarray(psi)), np.sin(0.5 * np.asarray(psi))
    return np.stack(
        [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy],
        axis=-1,
    )


def quat_to_euler(q) -> np.ndarray:
    """(…,3) aircraft Euler angles ``(φ, θ, ψ)`` [rad] of quaternions (…,4)."""
    R = quat_to_matrix(q)
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    theta = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


#: The Levi-Civita symbol ε_ijk (3, 3, 3): ``(a × b)_i = ε_ijk a_j b_k`` in einsum form.
LEVI_CIVITA = np.zeros((3, 3, 3))
LEVI_CIVITA[0, 1, 2] = LEVI_CIVITA[1, 2, 0] = LEVI_CIVITA[2, 0, 1] = 1.0
LEVI_CIVITA[0, 2, 1] = LEVI_CIVITA[2, 1, 0] = LEVI_CIVITA[1, 0, 2] = -1.0
LEVI_CIVITA.flags.writeable = False


def empty_columns(shape) -> np.ndarray:
    """An uninitialised float array of ``shape`` ``(..., k)`` whose k components are each
    contiguous: a view of a ``(k, ...)`` block, the last axis moved to the end.

    Same shape and meaning as ``np.empty(shape)``; only the memory order differs. The force
    model works component by component (``w[:, 2] * r``, ``out[:, 3] = ...``): on a row-major
    (T, 3) or (T, 6) array each such pass strides through memory, on this layout it is a
    contiguous pass (~1.6× faster, and a (k, T) block is rotated by one contiguous einsum).
    """
    shape = tuple(shape)
    n = len(shape)  # transpose, not np.moveaxis: the same view at a tenth of the call's cost
    return np.empty(shape[-1:] + shape[:-1]).transpose(tuple(range(1, n)) + (0,))


def empty_matrices(shape) -> np.ndarray:
    """An uninitialised float array of ``shape + (3, 3)`` whose nine entries are each contiguous
    over ``shape``: matrices written and read entry by entry (``R[:, i, j]``) and rotated by
    ``by_columns``, which is then free."""
    shape = tuple(shape)
    n = len(shape)
    return np.empty((3, 3) + shape).transpose(tuple(range(2, n + 2)) + (0, 1))


def by_columns(R) -> np.ndarray:
    """(3,3,T) contiguous copy of rotation matrices (T,3,3): ``out[i, j] = R[:, i, j]``.

    Several vectors rotated by the same matrices go through this once; each rotation is then
    one contiguous einsum (``rig.blade.to_wing_by_columns``), about half the cost of the same
    einsum on the (T,3,3) matrices (``rig.blade.to_wing``).
    """
    return np.ascontiguousarray(R.transpose(1, 2, 0))


def cross(a, b) -> np.ndarray:
    """``a × b`` for vectors ``(..., 3)`` (broadcasting), as ``np.cross`` but written out by
    component into one output (:func:`empty_columns`): np.cross's axis moves and copies cost
    ~6× the arithmetic on (T, 3) arrays."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = empty_columns(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    np.multiply(a1, b2, out=out[..., 0])
    out[..., 0] -= a2 * b1
    np.multiply(a2, b0, out=out[..., 1])
    out[..., 1] -= a0 * b2
    np.multiply(a0, b1, out=out[..., 2])
    out[..., 2] -= a1 * b0
    return out
