"""Translational (delayed-stall) lift and drag of each strip, quasi-steady.

Per strip (Dickinson, Lehmann & Sane 1999; Sane & Dickinson 2001)::

    dD = −½ ρ U² c C_D(α) û dr,   dL = ½ ρ U² c C_L(α) ê_L dr

in the chord–normal plane of the strip, with ``(u_c, u_n)`` the flow over the strip's rotation
axis in wing-frame components (``rig.blade``), ``U = |(u_c, u_n)|``, the signed angle of attack
``α = atan2(−u_n, u_c)`` (|α| = α_geo for the plain strokes) and ``ê_L = (−û_n, û_c)``, ``û``
turned +90° about y_w. C_L is odd in α, changes sign again through |α| = 90° (flow from the
trailing edge), and C_D is even (``rig.coefficients``), so the lift's chord-normal component
always opposes the strip's normal velocity u_n — the plate is pushed back by the fluid it moves
into — for both half-strokes, both wings and flow from either edge.
Forces act at the chordwise centre of pressure ``Wing.cop_chord_fraction(α)``::

    F_x = ½ρ c dr U (−C_L u_n − C_D u_c),   F_z = ½ρ c dr U (C_L u_c − C_D u_n)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robowing.rig.blade import BladeMotion
from robowing.rig.coefficients import CoefficientSet
from robowing.rig.strip_loads import strip_wrench_wing

__all__ = ["StripFlow", "strip_flow", "angle_of_attack", "translational_wrench"]


def angle_of_attack(u_c, u_n) -> np.ndarray:
    """Signed effective angle of attack [rad] of the chordwise flow ``(u_c, u_n)``."""
    return np.arctan2(-u_n, u_c)


@dataclass(frozen=True)
class StripFlow:
    """The flow over each strip's rotation axis, (T,N) arrays: wing-frame components ``u_c``,
    ``u_n`` [m/s], speed ``U`` [m/s], signed ``alpha`` [rad] and the centre of pressure's offset
    ``d_cp`` ahead of the rotation axis [m]."""

    u_c: np.ndarray
    u_n: np.ndarray
    speed: np.ndarray
    alpha: np.ndarray
    d_cp: np.ndarray


def strip_flow(bm: BladeMotion, u_c, u_n, cop_fraction) -> StripFlow:
    alpha = angle_of_attack(u_c, u_n)
    speed = np.sqrt(u_c * u_c + u_n * u_n)  # not np.hypot: 10x slower here
    return StripFlow(u_c, u_n, speed, alpha, bm.chord_offset(cop_fraction(alpha)))


def translational_wrench(bm: BladeMotion, flow: StripFlow, rho: float, cs: CoefficientSet, scale=None, out=None) -> np.ndarray:
    """(T,6) wrench in W about the origin [N, N·m] of the strips' lift and drag (``scale``,
    ``out``: ``rig.strip_loads.strip_wrench_wing``'s)."""
    u_c, u_n = flow.u_c, flow.u_n
    k = (0.5 * rho) * flow.speed * (bm.chord * bm.width)
    cl, cd = cs.lift_drag(flow.alpha)
    # ê_L = (−û_n, û_c): û turned +90° about y_w. C_L(α) already changes sign past |α| = 90°
    # (rig.coefficients), so no sign(u_c) here: with both, flow from the trailing edge got the
    # lift reversed twice (docs/frames.md, "Flow direction and force signs").
    F_x = k * (-cl * u_n - cd * u_c)
    F_z = k * (cl * u_c - cd * u_n)
    return strip_wrench_wing(bm.r, flow.d_cp, F_x, F_z, scale, out)
