"""The periodic hover: trim, the stroboscopic map, the orbit's monodromy and the averaged model.

* :func:`stroboscopic_map` — one wingbeat of free flight from the 8 states
  ``(u, v, w, p, q, r, φ, θ)`` at a stroke reversal (heading 0, origin 0), batched.
* :func:`trim` — first the wingbeat-mean X, Z and pitch moment M of the body held still at pitch
  θ are zeroed against gravity by two kinematic controls and θ (a cheap guess); then the
  periodic orbit itself by shooting: the 8 states at the reversal together with the two
  controls such that the stroboscopic map returns the states (8 equations) and the body does not
  drift on average (mean forward and vertical earth velocity zero: 2 equations). Solved with
  ``scipy.optimize.root`` (hybrid Powell) on states scaled by ``FlightModel.state_scales``, then
  polished by Newton to ≤ ``tol`` of each state's scale.
* :func:`hover_monodromy` — the orbit's monodromy on the 8 states and, separately, on the neutral
  position and heading (their multipliers are 1 by the symmetry of the equations: nothing in
  them depends on where the insect is or which way it faces).
* :func:`averaged_jacobian` — the wingbeat mean of the time-periodic Jacobian ∂f/∂x at the hover
  point (the averaged model); :func:`aero_derivatives` its aerodynamic part, the 6×6 derivative
  matrix the virtual rig measures.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robowing.flight.controls import CONTROL_NAMES, FlightControls
from robowing.flight.floquet import FloquetResult, central_jacobian, floquet, monodromy, rk4_periods
from robowing.flight.model import STATE8, FlightModel
from robowing.kinematics.config import InputError, require_choice
from robowing.kinematics.frames import quat_to_euler, quat_to_matrix

__all__ = [
    "normalise_quaternions",
    "stroboscopic_map",
    "HoverTrim",
    "trim",
    "trim_mean_loads",
    "mean_hover_loads",
    "HoverFloquet",
    "hover_monodromy",
    "averaged_jacobian",
    "aero_derivatives",
    "orbit_over_wingbeat",
    "NEUTRAL_STATES",
    "control_jacobian",
    "CONTROL_STEP",
    "frozen_wake",
    "trim_with_frozen_wake",
]

#: Neutral states (the insect's position and heading), reported apart from the 8.
NEUTRAL_STATES = ("psi", "x", "y", "z")
#: Relative central-difference step for monodromy and Jacobians (of each state's scale); the
#: hawkmoth's exponents are the same to 1e-4 1/s for steps of 1e-5 to 1e-7.
REL_STEP = 1e-6
#: Central-difference step of a kinematic control [rad].
CONTROL_STEP = 1e-6


def normalise_quaternions(X: np.ndarray) -> np.ndarray:
    X[:, 3:7] /= np.linalg.norm(X[:, 3:7], axis=1, keepdims=True)
    return X


def stroboscopic_map(model: FlightModel, x8, controls: FlightControls | None = None, psi=0.0, n_wingbeats: int = 1) -> np.ndarray:
    """Full states (K,13) after ``n_wingbeats`` from the 8 states ``x8`` (K,8) at a reversal,
    under ``model``'s controls or, if given, ``controls`` (the same insect)."""
    if controls is not None:
        model = model.with_controls(controls)
    X0 = model.state13(x8, psi)
    return rk4_periods(model.rhs, X0, model.period_s, model.steps_per_wingbeat, n_wingbeats, normalise_quaternions)


def _map8_and_drift(model: FlightModel, x8) -> tuple[np.ndarray, np.ndarray]:
    X = stroboscopic_map(model, x8)
    return model.state8(X), X[:, :3] / model.period_s


def mean_hover_loads(model: FlightModel, theta: float) -> np.ndarray:
    """(6,) wingbeat-mean load on the body held still at pitch ``theta`` [N, N·m about O, in B]:
    aerodynamics, gravity and the wings' inertial reaction."""
    j = np.arange(model.n_phase)
    zero = np.zeros((model.n_phase, 3))
    aero = model.aero_wrench(j, zero, zero)
    g_B = model.g_m_s2 * np.array([-np.sin(theta), 0.0, np.cos(theta)])
    F = aero[:, :3] + model.mass_kg * g_B - model.Sdd
    T = aero[:, 3:] + np.cross(model.S, g_B) - model.H
    return np.concatenate([F, T], axis=1).mean(axis=0)


def _free_indices(free) -> list[int]:
    for f in free:
        require_choice("trim controls", f, CONTROL_NAMES)
    if len(free) != 2 or len(set(free)) != 2:
        raise InputError(f"trim controls = {tuple(free)!r}: need two different names of {CONTROL_NAMES}")
    return [CONTROL_NAMES.index(f) for f in free]


def trim_mean_loads(model: FlightModel, free=("stroke_amplitude_rad", "mean_stroke_rad")) -> tuple[FlightControls, float, np.ndarray]:
    """Controls and pitch θ that zero the wingbeat-mean X, Z and M of the body held still.

    Returns (controls, θ, residual (3,) [X/mg, Z/mg, M/(mg R)])."""
    from scipy.optimize import root  # here: importing scipy.optimize costs ~0.7 s, and only a trim needs it

    idx = _free_indices(free)
    c0 = model.controls.vector()
    W = model.mass_kg * model.species.g_m_s2
    R = model.species.wing_length_m

    def fun(z):
        c = c0.copy()
        c[idx] = z[:2]
        if not np.all(np.isfinite(z)):
            return np.full(3, np.inf)
        m = model.with_controls(FlightControls.from_vector(c))
        L = mean_hover_loads(m, z[2])
        return np.array([L[0] / W, L[2] / W, L[4] / (W * R)])

    sol = root(fun, np.r_[c0[idx], 0.0], method="hybr", options={"xtol": 1e-12, "factor": 0.1})
    c = c0.copy()
    c[idx] = sol.x[:2]
    return FlightControls.from_vector(c), float(sol.x[2]), fun(sol.x)


@dataclass(frozen=True)
class HoverTrim:
    """The periodic hover of one model.

    ``model``: the FlightModel under the trimmed controls; ``state8`` (8,) the orbit at the
    reversal (t̂ = 0), ``STATE8`` order; ``residual_scaled`` (8,) (P(x) − x)/scale;
    ``drift_earth_m_s`` (3,) mean velocity over a wingbeat in E; ``orbit8`` (N+1, 8) the orbit
    at every step of one wingbeat; ``amplitudes`` state -> peak-to-peak over the wingbeat;
    ``mean_loads_guess``: the first stage (body held still) — controls, θ and its residual.
    """

    model: FlightModel
    state8: np.ndarray
    residual_scaled: np.ndarray
    drift_earth_m_s: np.ndarray
    orbit8: np.ndarray
    amplitudes: dict
    free_controls: tuple
    mean_loads_guess: dict = field(default_factory=dict)
    iterations: int = 0

    @property
    def controls(self) -> FlightControls:
        return self.model.controls

    @property
    def periodicity_error(self) -> float:
        """max |P(x) − x| / scale over the 8 states."""
        return float(np.max(np.abs(self.residual_scaled)))


def orbit_over_wingbeat(model: FlightModel, x8) -> np.ndarray:
    """(N+1, 13) the full state at every step of one wingbeat from ``x8`` (8,)."""
    _, rec = rk4_periods(model.rhs, model.state13(x8), model.period_s, model.steps_per_wingbeat, 1, normalise_quaternions, record=True)
    return rec[:, 0, :]


def trim(model: FlightModel, free=("stroke_amplitude_rad", "mean_stroke_rad"), tol: float = 1e-9, max_newton: int = 8) -> HoverTrim:
    """The periodic hover: see the module docstring. ``tol`` on each scaled state (≤ 1e-8).

    The hover is symmetric: the search runs over symmetric controls starting from the mean of
    ``model``'s two wings (``FlightControls.vector``); per-wing offsets are for what flies from it.
    """
    from scipy.optimize import root

    idx = _free_indices(free)
    controls0, theta0, res0 = trim_mean_loads(model, free)
    scale = model.state_scales()
    U = model.reference_speed_m_s
    c_base = controls0.vector()
    c_step = 1e-6

    def controls_of(z):
        c = c_base.copy()
        c[idx] = z[8:]
        return FlightControls.from_vector(c)

    def residual_and_jac(z, want_jac=True):
        x8 = z[:8] * scale
        m = model.with_controls(controls_of(z))
        if want_jac:
            steps = REL_STEP * scale

            def step(X):
                y, d = _map8_and_drift(m, X)
                return np.concatenate([y, d[:, [0, 2]]], axis=1)

            y0, Mx = monodromy(step, x8, steps)
        else:
            y, d = _map8_and_drift(m, x8[None])
            y0 = np.concatenate([y[0], d[0, [0, 2]]])
        r = np.concatenate([(y0[:8] - x8) / scale, y0[8:] / U])
        if not want_jac:
            return r, None
        J = np.zeros((10, 10))
        J[:8, :8] = (Mx[:8] * scale[None, :] - np.diag(scale)) / scale[:, None]
        J[8:, :8] = Mx[8:] * scale[None, :] / U
        c0 = controls_of(z).vector()

        def with_trimmed(C):  # (K, len(idx)) values of the trimmed controls -> (K, 10) residual terms
            rows = []
            for values in C:
                c = c0.copy()
                c[idx] = values
                y, d = _map8_and_drift(model.with_controls(FlightControls.from_vector(c)), x8[None])
                rows.append(np.concatenate([(y[0] - x8) / scale, d[0, [0, 2]] / U]))
            return np.array(rows)

        J[:, 8:] = central_jacobian(with_trimmed, c0[idx], c_step)
        return r, J

    z = np.zeros(10)
    z[7] = theta0 / scale[7]
    z[8:] = c_base[idx]
    # Powell's hybrid method asks for the Jacobian rarely (rank-1 updates in between): the
    # residual is one wingbeat of one state, the Jacobian a batch of 17 plus 4 control runs.
    sol = root(lambda z: residual_and_jac(z, False)[0], z, jac=lambda z: residual_and_jac(z, True)[1], method="hybr", options={"xtol": 1e-13, "factor": 0.1})
    z = sol.x
    r, J = residual_and_jac(z)
    it = 0
    while np.max(np.abs(r)) > tol and it < max_newton:
        z = z - np.linalg.solve(J, r)
        r, J = residual_and_jac(z)
        it += 1
    if not np.all(np.isfinite(r)) or np.max(np.abs(r)) > 1e-6:
        raise InputError(f"trim: no periodic hover found for {model.species.name} (largest scaled residual {np.max(np.abs(r)):.3g})")
    m = model.with_controls(controls_of(z))
    x8 = z[:8] * scale
    y, d = _map8_and_drift(m, x8[None])
    orbit = orbit_over_wingbeat(m, x8)
    o8 = m.state8(orbit)
    amp = {name: float(np.ptp(o8[:, i])) for i, name in enumerate(STATE8)}
    amp["x"], amp["z"] = float(np.ptp(orbit[:, 0])), float(np.ptp(orbit[:, 2]))
    guess = {"controls": controls0.as_dict()["right"], "theta_rad": theta0, "residual": res0.tolist()}
    return HoverTrim(m, x8, (y[0] - x8) / scale, d[0], o8, amp, tuple(free), guess, int(sol.nfev) + it)


@dataclass(frozen=True)
class HoverFloquet:
    """Floquet analysis of the hover orbit: ``result`` on the 8 states (``STATE8``), the
    monodromy ``M`` (8,8), and the neutral block ``M_neutral`` (4,4) over ``NEUTRAL_STATES``
    with its multipliers ``neutral_multipliers`` (named)."""

    result: FloquetResult
    M: np.ndarray
    M_neutral: np.ndarray
    neutral_multipliers: dict
    coupling: np.ndarray  # (4, 8): how the 8 states drive position and heading over a wingbeat


def hover_monodromy(trimmed: HoverTrim) -> HoverFloquet:
    """The monodromy of the orbit on the 8 states and the neutral 4, in one batch of 24 states."""
    m = trimmed.model
    scale = m.state_scales()
    R = m.species.wing_length_m

    def step(Z):
        X0 = m.state13(Z[:, :8], Z[:, 8])
        X0[:, :3] = Z[:, 9:12]
        X = rk4_periods(m.rhs, X0, m.period_s, m.steps_per_wingbeat, 1, normalise_quaternions)
        return np.concatenate([FlightModel.state8(X), _heading(X)[:, None], X[:, :3]], axis=1)

    z0 = np.concatenate([trimmed.state8, np.zeros(4)])
    steps = REL_STEP * np.concatenate([scale, [1.0, R, R, R]])
    M12 = central_jacobian(step, z0, steps)
    M8 = M12[:8, :8]
    Mn = M12[8:, 8:]
    mu_n = np.linalg.eigvals(Mn)
    neutral = {name: [float(Mn[i, i].real), 0.0] for i, name in enumerate(NEUTRAL_STATES)}
    neutral["eigenvalues"] = [[float(v.real), float(v.imag)] for v in mu_n]
    return HoverFloquet(floquet(M8, m.period_s), M8, Mn, neutral, M12[8:, :8])


def _heading(X) -> np.ndarray:
    return quat_to_euler(X[:, 3:7])[:, 2]


def averaged_jacobian(model: FlightModel, x8_ref) -> tuple[np.ndarray, np.ndarray]:
    """(8,8) wingbeat mean of ∂f/∂x (``STATE8``) and the per-phase Jacobians, by central
    differences in one batch.

    ``x8_ref`` (8,): a fixed state, at all 2N tabulated phases (the averaged model at a fixed
    point); or (N(+1), 8): an orbit sampled at every RK4 step, each at its own phase 2k.
    """
    scale = model.state_scales()
    h = REL_STEP * scale
    x = np.asarray(x8_ref, dtype=float)
    if x.ndim == 1:
        phases = np.arange(model.n_phase)
        x = np.broadcast_to(x, (phases.size, 8))
    else:
        x = x[: model.steps_per_wingbeat]
        phases = 2 * np.arange(x.shape[0])
    P = phases.size
    E = np.diag(h)
    X = np.concatenate([x[:, None, :] + E[None], x[:, None, :] - E[None]], axis=1).reshape(P * 16, 8)
    F = model.rhs8(np.repeat(phases, 16), X).reshape(P, 16, 8)
    A = np.swapaxes((F[:, :8] - F[:, 8:]) / (2 * h)[None, :, None], 1, 2)
    return A.mean(axis=0), A


def aero_derivatives(model: FlightModel) -> tuple[np.ndarray, np.ndarray]:
    """(6,6) wingbeat mean of ∂(aerodynamic wrench about O)/∂[u, v, w, p, q, r] at rest, and the
    per-phase matrices (2N, 6, 6): the free-flight model's stability-derivative matrix."""
    scale = model.state_scales()[:6]
    h = REL_STEP * scale
    P = model.n_phase
    E = np.diag(h)
    Y = np.vstack([E, -E])
    j = np.repeat(np.arange(P), 12)
    Yt = np.tile(Y, (P, 1))
    W = model.aero_wrench(j, Yt[:, :3], Yt[:, 3:]).reshape(P, 12, 6)
    D = np.swapaxes((W[:, :6] - W[:, 6:]) / (2 * h)[None, :, None], 1, 2)
    return D.mean(axis=0), D


def control_jacobian(trimmed: HoverTrim, inputs) -> np.ndarray:
    """(8, k) ∂P/∂u of the stroboscopic map at the orbit, for k control inputs, by central
    differences (step :data:`CONTROL_STEP`): the B matrix of the discrete hover system
    ``δx_{k+1} = M δx_k + B δu_k`` (``M`` from :func:`hover_monodromy`).

    ``inputs``: a list of per-wing offsets, each ``{"right": {name: weight}, "left": {...}}``
    over ``controls.CONTROL_NAMES`` — e.g. a symmetric angle-of-attack input
    ``{"right": {"alpha_mid_rad": 1}, "left": {"alpha_mid_rad": 1}}`` or a differential one with
    weights +1 and −1. The input is held over the whole wingbeat.
    """
    m = trimmed.model
    x8 = trimmed.state8[None]

    def after_one_wingbeat(U):  # (K, k) input values -> (K, 8): each row flies its own controls
        return np.vstack([FlightModel.state8(stroboscopic_map(m, x8, m.controls.with_offsets(**_offsets(u, inputs)))) for u in U])

    return central_jacobian(after_one_wingbeat, np.zeros(len(inputs)), CONTROL_STEP)


def _offsets(u, inputs) -> dict:
    """Per-wing offsets ``{"right": {name: value}, "left": {...}}`` of input values ``u`` (k,)
    along the directions ``inputs`` (:func:`control_jacobian`)."""
    out: dict = {"right": {}, "left": {}}
    for value, direction in zip(u, inputs):
        for side in out:
            for name, weight in direction.get(side, {}).items():
                out[side][name] = out[side].get(name, 0.0) + float(value) * float(weight)
    return out


def _orbit_at_phases(model: FlightModel, orbit13: np.ndarray) -> np.ndarray:
    """(2N, 13) the orbit at every tabulated phase: the steps as recorded, the half-steps as the
    mean of their neighbours (quaternion renormalised) — enough for a frozen wake."""
    N = model.steps_per_wingbeat
    X = np.empty((2 * N, 13))
    X[0::2] = orbit13[:N]
    X[1::2] = 0.5 * (orbit13[:N] + orbit13[1 : N + 1])
    return normalise_quaternions(X)


def frozen_wake(model: FlightModel, orbit13: np.ndarray, k_w: float | None = None, tau_strokes: float | None = None) -> dict:
    """The rig's wake flow (``rig.wake``) evaluated on a periodic orbit and tabulated per phase:
    side -> (A (2N,3), B (2N,3)), the flow ``A + r B`` at strip radius r in today's wing frame.

    As in ``rig.wake.wake_flow_wing``: each strip meets a lab-fixed flow ``k_w`` times the velocity
    it had at the middle of the previous half-stroke, decaying with ``τ_w`` from the latest
    reversal; the past velocity ``v_H + r ω_W × y_W`` is taken on the orbit (periodic, so the
    previous half-stroke is a quarter period back modulo the wingbeat) and carried through the
    earth frame into today's wing frame. ``k_w``, ``τ_w`` default to ``data/models/quasi_steady.toml``.
    """
    from robowing.rig.model import load_rig_config

    cfg = load_rig_config()
    k_w = cfg.wake_flow_fraction if k_w is None else float(k_w)
    tau = cfg.wake_decay_strokes if tau_strokes is None else float(tau_strokes)
    P = model.n_phase
    X = _orbit_at_phases(model, orbit13)
    R_BE = quat_to_matrix(X[:, 3:7])
    V, w = X[:, 7:10], X[:, 10:13]
    v_H = V + np.cross(w, model.body.hinge_body_m)
    t_hat = model.t_hat
    out = {}
    for side in ("right", "left"):
        tb = model.tables[side]
        t_rev = model.controls.side(side).stroke().last_reversal(t_hat)
        j_pm = np.round(((t_rev - 0.25) % 1.0) * P).astype(int) % P
        b_past = np.cross(w[j_pm] + tb["w"][j_pm], tb["R"][j_pm][:, :, 1])
        carry = np.einsum("pji,pjk->pik", R_BE, R_BE[j_pm])  # R_BE(t)^T R_BE(t_past)
        to_wing = lambda v: np.einsum("pji,pj->pi", tb["R"], np.einsum("pij,pj->pi", carry, v))  # noqa: E731
        decay = (k_w * np.exp(-(t_hat - t_rev) / tau))[:, None]
        out[side] = (decay * to_wing(v_H[j_pm]), decay * to_wing(b_past))
    return out


def trim_with_frozen_wake(model: FlightModel, free=("stroke_amplitude_rad", "mean_stroke_rad"), iterations: int = 2, **kw) -> HoverTrim:
    """Trim with the rig's wake frozen on the orbit: trim without wake, freeze the wake on that
    orbit, trim again with it held fixed, and repeat ``iterations`` times (the body's motion is
    small, so the wake converges in two or three)."""
    tr = trim(model.with_wake(None), free, **kw)
    for _ in range(iterations):
        wf = frozen_wake(tr.model, orbit_over_wingbeat(tr.model, tr.state8))
        tr = trim(tr.model.with_wake(wf), free, **kw)
    return tr
