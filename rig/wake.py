"""Wake capture: the wing meeting, after each stroke reversal, the flow its last half-stroke left.

Not part of the Sane & Dickinson quasi-steady model. Dickinson, Lehmann & Sane (1999, Science
284:1954, Figs. 3–4) measured a force peak immediately after stroke reversal that persists when
the wing stops ("freeze" experiments) and attributed it to the wing moving back into the
velocity field induced by the vortices of the previous stroke; Birch & Dickinson (2003, J Exp
Biol 206:2257) confirmed with DPIV that the wake flow raises the relative velocity at the start
of each stroke. We model that flow, not the force:

    u_fluid(t) = k_w · v_axis(t_mid,prev) · exp(−(t − t_rev) / τ_w),   t > t_rev

(``t_mid,prev = t_rev − T/4``, the middle of the previous half-stroke)

— a lab-fixed fluid velocity at each strip equal to a fraction ``k_w`` of the velocity the strip
had at the middle of the previous half-stroke (so it points along the previous stroke, against
the new motion), decaying from the latest reversal ``t_rev`` with time constant τ_w. The wake
force is the translational force with the relative velocity ``u − u_fluid`` minus the
translational force with ``u``. It is zero on the first half-stroke from rest (no previous
stroke). τ_w is a fraction of the stroke period: the time scale is **convective**, so the
model keeps FCT = n·ω·f(ω/n) exactly and cannot produce a quadratic dependence on n.

The parameters (``data/models/quasi_steady.toml``) were fixed before any FCT result was
looked at: k_w = 0.5 gives a post-reversal force peak of the order of half the mid-stroke
translational force, as in Dickinson et al. (1999) Fig. 3; τ_w = 0.1 stroke makes it decay
within the first fifth of the half-stroke as their traces do. Both are read from the published
figures' description, not digitised — treat them as an order-of-magnitude model; switch the
component off to see its share.
"""

from __future__ import annotations

import numpy as np

from robowing.kinematics.trajectory import Trajectory, quarter_stroke_offset, trajectory_at
from robowing.kinematics.frames import cross
from robowing.rig.blade import BladeMotion
from robowing.rig.coefficients import CoefficientSet
from robowing.rig.translational import StripFlow, strip_flow, translational_wrench

__all__ = ["wake_flow_wing", "wake_wrench"]


def wake_flow_wing(
    traj: Trajectory, side: str, k_w: float, tau_strokes: float, sl: slice, R_wing_cols=None
) -> tuple[np.ndarray, np.ndarray]:
    """The wake flow at strip radius r is ``A + r B`` in current wing-frame components.

    Returns ``A`` (T,3) [m/s] and ``B`` (T,3) [1/s] (components contiguous,
    ``kinematics.frames.empty_columns``): a strip's past velocity is
    ``V_past + r (ω_past × y_w,past)``, carried through the lab into today's wing frame.
    ``R_wing_cols``: ``kinematics.frames.by_columns(R_wing_to_stroke[sl])`` if the caller has it.
    """
    spec = traj.spec
    n = spec.freq_hz
    t = traj.t_s[sl]
    k_rev = spec.stroke.reversal_index(n * t)
    t_rev = spec.stroke.reversal_time(k_rev) / n
    t_prev_mid = t_rev - 0.25 / n
    active = t_prev_mid >= -1e-9
    if not np.any(active):
        return np.zeros((t.size, 3)), np.zeros((t.size, 3))
    # Past velocities at each distinct previous mid-half-stroke (a few per run). They sit on
    # the quarter-stroke grid (kinematics.trajectory.quarter_stroke_grid), 4 n t = j − c: index
    # them by their grid step from the earliest (no sort; np.unique's cost a sample was the
    # wake's largest), a few unused steps included. The reversal k is at 4 n t_rev = 1 + 2k − c
    # (waveforms: θ = π/2 + kπ), so the middle of the half-stroke before it is grid step j = 2k.
    c = quarter_stroke_offset(spec)
    keys = (2.0 * k_rev).astype(np.int64)
    first = int(keys.min())
    inverse = keys - first
    last = int(keys.max())
    grid = traj.quarter_strokes
    if grid is not None and grid.quarter_stroke_first <= first and last < grid.quarter_stroke_first + grid.t_s.size:
        # Computed with the run's samples: the points first..last of it.
        past_sl = slice(first - grid.quarter_stroke_first, last + 1 - grid.quarter_stroke_first)
    else:
        # (Before the start the grid's times are clamped to it: those samples have no wake.)
        grid = trajectory_at(spec, np.maximum((np.arange(first, last + 1) - c) / (4.0 * n), 0.0), quarter_strokes=False)
        past_sl = slice(None)
    omega_past, _ = grid.wing_rates(side, past_sl)
    b_past = cross(omega_past, grid.wings[side].R_wing_to_stroke[past_sl, :, 1])
    R_SL_past = grid.R_stroke_to_lab[past_sl]
    to_lab = lambda v: np.einsum("kij,kj->ik", R_SL_past, v)  # noqa: E731  (3, K)
    a_past = to_lab(grid.velocity_plane_stroke_m_s[past_sl])
    # Carried into today's wing frame, v_W = R_WSᵀ R_SLᵀ v_lab, component by component along
    # T: two einsums on (3, 3, T) views, each entry along time, and a broadcast decay. (einsum
    # reads the views' strides; the plane's pose is a slice of the samples' and the grid's
    # block, which kinematics.frames.by_columns would copy.)
    R_SL = traj.R_stroke_to_lab[sl].transpose(1, 2, 0)
    R_WS = traj.wings[side].R_wing_to_stroke[sl].transpose(1, 2, 0) if R_wing_cols is None else R_wing_cols
    decay = np.where(active, k_w * np.exp(-(t - t_rev) * n / tau_strokes), 0.0)

    def to_wing_decayed(v_lab_K) -> np.ndarray:
        v_W = np.einsum("jit,jt->it", R_WS, np.einsum("jit,jt->it", R_SL, np.take(v_lab_K, inverse, axis=1)))
        v_W *= decay
        return v_W.T

    # A is zero when the plane had no velocity to leave behind.
    A = to_wing_decayed(a_past) if np.any(a_past) else np.zeros((t.size, 3))
    return A, to_wing_decayed(to_lab(b_past))


def wake_wrench(bm: BladeMotion, flow: StripFlow, wake_flow, rho: float, cs: CoefficientSet, cop_fraction, translational, scale=None, out=None) -> np.ndarray:
    """(T,6) wake wrench in W: the translational wrench with the flow relative to the wake,
    minus ``translational``, the wrench already computed without it (with the same ``scale``,
    ``rig.strip_loads.strip_wrench_wing``'s, as is ``out``). ``wake_flow = (A, B)``; ``A``
    None when it is zero (a plane that does not translate leaves no uniform flow)."""
    A, B = wake_flow
    uc = flow.u_c - (B[:, 0:1] * bm.r if A is None else A[:, 0:1] + B[:, 0:1] * bm.r)
    un = flow.u_n - (B[:, 2:3] * bm.r if A is None else A[:, 2:3] + B[:, 2:3] * bm.r)
    w = translational_wrench(bm, strip_flow(bm, uc, un, cop_fraction), rho, cs, scale, out)
    w -= translational
    return w
