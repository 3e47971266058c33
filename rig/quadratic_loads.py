"""Loads that are linear in the wing's angular acceleration and quadratic in its angular velocity.

With the stroke-plane origin still (``V ≡ 0``, ``a_O ≡ 0``: every run the exact span path
plays, ``rig.exact_span``), two components of the wing's load are, in wing-frame (W)
components, a constant matrix times the same nine functions of time:

- the wing's inertia, ``−(ω̇ × s + ω × (ω × s), J ω̇ + ω × J ω)`` (``rig.body_loads``), and
- the added mass, ``−m_a (v_n ω_y, −v_n ω_x, v̇_n)`` with ``v_n = r ω_x − d ω_y`` and its couples
  (``rig.added_mass``),

both of the form ``W(t) = M b(t)``, ``b = (ω̇_x, ω̇_y, ω̇_z, ω_x², ω_y², ω_z², ω_x ω_y, ω_x ω_z,
ω_y ω_z)``. One (6k, 9) by (9, T) matrix product then gives k such wrenches at once, in place of
the dozens of whole-array passes their formulas take one term at a time.

The matrix is not written out a second time: :func:`quadratic_load_matrix` reads it off the
component's own function, evaluated on nine probe samples (unit ω̇, unit ω, and the sums of two
unit ω's for the mixed products), so the formulas stay in their modules. It is exact for a load
of this form, to round-off in the probes' sums; ``tests/test_quadratic_loads.py`` holds
``M b`` to the functions on random rates.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

__all__ = ["N_BASIS", "quadratic_basis", "quadratic_load_matrix"]

#: ω̇ (3), the squares ω_j² (3) and the products ω_j ω_k, j < k (3).
N_BASIS = 9
_PAIRS = tuple(combinations(range(3), 2))  # (0, 1), (0, 2), (1, 2): the order of b[6:9]


def quadratic_basis(omega_cols: np.ndarray, omega_dot_cols: np.ndarray) -> np.ndarray:
    """(9, T) basis ``b(t)`` (module docstring) of the angular velocity and acceleration, given
    as (3, T) components [rad/s, rad/s²] in any one frame."""
    out = np.empty((N_BASIS, omega_cols.shape[-1]))
    np.copyto(out[:3], omega_dot_cols)
    for j in range(3):
        np.multiply(omega_cols[j], omega_cols[j], out=out[3 + j])
    for m, (j, k) in enumerate(_PAIRS):
        np.multiply(omega_cols[j], omega_cols[k], out=out[6 + m])
    return out


def _probes() -> tuple[np.ndarray, np.ndarray]:
    """(9, 3) angular velocities and accelerations of the probe samples: ω̇ = e_j; ω = e_j;
    ω = e_j + e_k."""
    eye = np.eye(3)
    omega = np.zeros((N_BASIS, 3))
    omega_dot = np.zeros((N_BASIS, 3))
    omega_dot[:3] = eye
    omega[3:6] = eye
    for m, (j, k) in enumerate(_PAIRS):
        omega[6 + m] = eye[j] + eye[k]
    return omega, omega_dot


def quadratic_load_matrix(load) -> np.ndarray:
    """(6, 9) matrix ``M`` with ``load(ω, ω̇) = (M b)ᵀ`` for a load linear in ω̇ and homogeneous
    quadratic in ω (no constant, no ω̇·ω terms).

    ``load(omega, omega_dot)``: (n,3) rates in, (n,6) wrench out (any frame and units). The
    columns for ω̇_j and ω_j² are the load at the unit probes; the one for ω_j ω_k is what the
    probe ``e_j + e_k`` gives beyond the two squares.
    """
    omega, omega_dot = _probes()
    w = np.asarray(load(omega, omega_dot), dtype=float)  # (9, 6)
    M = np.empty((6, N_BASIS))
    M[:, :6] = w[:6].T
    for m, (j, k) in enumerate(_PAIRS):
        M[:, 6 + m] = w[6 + m] - w[3 + j] - w[3 + k]
    return M
