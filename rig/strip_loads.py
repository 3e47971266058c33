"""Summing strip loads into a wrench about the stroke-axis origin, in wing-frame components."""

from __future__ import annotations

import numpy as np

from robowing.kinematics.frames import empty_columns

__all__ = ["strip_wrench_wing"]


def strip_wrench_wing(r, d, F_x, F_z, scale=None, out: np.ndarray | None = None) -> np.ndarray:
    """(T,6) wrench in W about the W origin from chordwise and normal strip forces at
    ``p = (d, r, 0)``.

    ``r`` (N,) radius [m]; ``d`` (N,) or (T,N) chordwise offset ahead of the axis [m];
    ``F_x, F_z`` (T,N) strip forces [N]. ``p × F = (r F_z, −d F_z, −r F_x)``. ``scale`` (6,):
    each wrench column times its own factor (``rig.exact_span``'s planform moments for a unit
    strip), fused into the same pass. ``out``: a (T,6) array to write into; else a new one with
    contiguous columns (``kinematics.frames.empty_columns``).
    """
    if out is None:
        out = empty_columns((F_x.shape[0], 6))
    s = np.ones(6) if scale is None else np.asarray(scale, dtype=float)
    if F_x.shape[1] == 1:  # one strip (rig.exact_span's unit strip): no sums over strips
        f_x, f_z, r1 = F_x[:, 0], F_z[:, 0], float(r[0])
        np.multiply(f_x, s[0], out=out[:, 0])
        out[:, 1] = 0.0
        np.multiply(f_z, s[2], out=out[:, 2])
        np.multiply(f_z, r1 * s[3], out=out[:, 3])
        np.multiply(np.broadcast_to(d, F_z.shape)[:, 0], f_z, out=out[:, 4])
        np.multiply(out[:, 4], -s[4], out=out[:, 4])
        np.multiply(f_x, -r1 * s[5], out=out[:, 5])
        return out
    F_x.sum(axis=1, out=out[:, 0])
    out[:, 1] = 0.0
    F_z.sum(axis=1, out=out[:, 2])
    np.matmul(F_z, r, out=out[:, 3])
    np.negative((d * F_z).sum(axis=1), out=out[:, 4])
    np.negative(F_x @ r, out=out[:, 5])
    if scale is not None:
        out *= s
    return out
