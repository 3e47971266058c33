"""Free flight from the hover trim plus a perturbation, with a per-wingbeat controller hook.

:func:`simulate_flight` integrates the full nonlinear equations (``model.FlightModel``) for N
wingbeats with the fixed-step RK4 of ``floquet.rk4_periods``, wingbeat by wingbeat: after each
wingbeat ``controller(i, state8, t_s, model)`` may return new :class:`FlightControls` for the
next one (a hover controller, e.g. an LQR on the stroboscopic map, plugs in here) or ``None``
to keep them. The record holds every step's full state, the wing angles and the aerodynamic
wrench, so a log or a viewer can show the body and its flapping wings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from robowing.flight.controls import FlightControls
from robowing.flight.floquet import rk4_periods
from robowing.flight.hover import HoverTrim, normalise_quaternions
from robowing.flight.model import STATE8, FlightModel
from robowing.kinematics.config import InputError, require_choice, require_range
from robowing.kinematics.trajectory import SIDES

__all__ = ["FlightRun", "simulate_flight", "parse_perturbation", "FlightEnded", "OUTCOMES", "outcome", "estimate_flight_cost", "COST_THRESHOLDS"]

#: ``flight.outcome.status`` (docs/flight.md, "Outcome"): ``ok`` flew every wingbeat asked for;
#: ``left_envelope`` the controller's wings or the body left what the model flies (a waveform out of
#: range, the body tilted past 90°); ``non_finite`` a state or load became NaN or infinite (the
#: flight keeps the wingbeats before it; no NaN is ever written).
OUTCOMES = ("ok", "left_envelope", "non_finite")


def outcome(status: str = "ok", wingbeat: int | None = None, reason: str | None = None) -> dict:
    """``{"status", "wingbeat", "reason"}``: ``wingbeat`` the index (from 0) of the first wingbeat
    not flown — the number flown — or None when all were."""
    require_choice("outcome status", status, OUTCOMES)
    return {"status": status, "wingbeat": None if wingbeat is None else int(wingbeat), "reason": reason}


class FlightEnded(Exception):
    """Raised by a per-wingbeat controller to end the flight with an outcome other than ok."""

    def __init__(self, status: str, wingbeat: int, reason: str):
        super().__init__(f"wingbeat {wingbeat}: {reason}")
        self.status = status
        self.wingbeat = int(wingbeat)
        self.reason = reason

#: Units of the perturbable states (SI; angles may also be given as ``phi_deg``/``theta_deg``).
PERTURB_UNITS = {"u": "m/s", "v": "m/s", "w": "m/s", "p": "rad/s", "q": "rad/s", "r": "rad/s", "phi": "rad", "theta": "rad"}


@dataclass(frozen=True)
class FlightRun:
    """One free flight, sampled at every RK4 step (N per wingbeat).

    ``t_s`` (T,); ``state`` (T,13) ``model.STATE13``; ``state8`` (T,8) ``STATE8``;
    ``wing_angles_rad`` side -> (T,2) stroke φ and rotation ψ; ``aero_wrench_body`` (T,6) about O
    in B [N, N·m]; ``beat_index`` (B+1,) the samples at the stroke reversals that start each
    wingbeat (and the end); ``controls`` the controls of each wingbeat (B); ``perturbation``
    (8,) added to the trim state; ``trim_state8`` (8,).
    """

    t_s: np.ndarray
    state: np.ndarray
    state8: np.ndarray
    wing_angles_rad: dict
    aero_wrench_body: np.ndarray
    beat_index: np.ndarray
    controls: list
    perturbation: np.ndarray
    trim_state8: np.ndarray
    meta: dict = field(default_factory=dict)
    outcome: dict = field(default_factory=outcome)
    aero_wrench_full_body: np.ndarray | None = None

    @property
    def beats8(self) -> np.ndarray:
        """(B+1, 8) the 8 states at each stroke reversal (wingbeat start)."""
        return self.state8[self.beat_index]

    @property
    def deviation_beats8(self) -> np.ndarray:
        """(B+1, 8) departure from the periodic orbit at each wingbeat start."""
        return self.beats8 - self.trim_state8


def parse_perturbation(text: str | None) -> np.ndarray:
    """``"u=0.01,theta_deg=1"`` -> (8,) over ``STATE8`` in SI (empty or None: zeros)."""
    out = np.zeros(8)
    if not text:
        return out
    seen: dict = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise InputError(f"--perturb item {item!r}: must be STATE=VALUE with STATE one of {', '.join(STATE8)} (or phi_deg, theta_deg)")
        key, value = (s.strip() for s in item.split("=", 1))
        deg = key.endswith("_deg") and key[:-4] in ("phi", "theta")
        name = key[:-4] if deg else key
        require_choice("--perturb state", name, STATE8)
        if name in seen:
            raise InputError(f"--perturb {key}: {name} is already given (as {seen[name]}); give each state once")
        seen[name] = key
        try:
            v = float(value)
        except ValueError:
            raise InputError(f"--perturb {key} = {value!r}: must be a number") from None
        v = require_range(f"--perturb {key}", v, -1e3, 1e3)
        out[STATE8.index(name)] = np.radians(v) if deg else v
    return out


def simulate_flight(
    trimmed: HoverTrim,
    perturbation=None,
    n_wingbeats: int = 20,
    controller: Callable | None = None,
) -> FlightRun:
    """Fly ``n_wingbeats`` from the trim orbit's reversal state plus ``perturbation`` (8,).

    ``controller(i, state8 (8,), t_s, model) -> FlightControls | None`` runs after wingbeat i; it
    may raise :class:`FlightEnded`. Controls the model cannot play (an ``InputError`` building the
    next wingbeat's model: a waveform out of range) end the flight as ``left_envelope``; a state
    or load that turns NaN or infinite ends it as ``non_finite``, without the failing wingbeat.
    Either way the run holds the wingbeats flown and ``FlightRun.outcome`` says what happened.
    """
    require_range("wingbeats", n_wingbeats, 1, 100000)
    if int(n_wingbeats) != n_wingbeats:
        raise InputError(f"wingbeats = {n_wingbeats!r}: must be a whole number")
    n_wingbeats = int(n_wingbeats)
    model = trimmed.model
    dx = np.zeros(8) if perturbation is None else np.asarray(perturbation, dtype=float)
    if dx.shape != (8,) or not np.all(np.isfinite(dx)):
        raise InputError(f"perturbation = {perturbation!r}: must be 8 finite numbers over {STATE8}")
    X = model.state13(trimmed.state8 + dx)
    N = model.steps_per_wingbeat
    h = model.period_s / N
    states = [X[0].copy()]
    wrench, full, angles = [], [], {s: [] for s in SIDES}
    controls_used: list[FlightControls] = []
    ended = outcome()
    j = (2 * np.arange(N)) % model.n_phase
    for i in range(n_wingbeats):
        # A state that runs away overflows inside the step: no warning lines, the check below ends it.
        with np.errstate(all="ignore"):
            X_new, rec = rk4_periods(model.rhs, X, model.period_s, N, 1, normalise_quaternions, record=True)
            w_beat = model.aero_wrench(j, rec[:-1, 0, 7:10], rec[:-1, 0, 10:13])
            f_beat = _full_wrench(model, j, rec[:-1, 0], w_beat)
        if not (np.all(np.isfinite(rec)) and np.all(np.isfinite(w_beat)) and np.all(np.isfinite(f_beat))):
            ended = outcome("non_finite", i, f"the state or the aerodynamic load became non-finite during wingbeat {i}")
            break
        X = X_new
        controls_used.append(model.controls)
        states.extend(rec[1:, 0])
        wrench.append(w_beat)
        full.append(f_beat)
        for s in SIDES:
            angles[s].append(np.stack([model.tables[s]["phi"][j], model.tables[s]["psi"][j]], axis=1))
        if controller is not None:
            try:
                new = controller(i, FlightModel.state8(X)[0], (i + 1) * model.period_s, model)
                if new is not None and i < n_wingbeats - 1:  # after the last wingbeat nothing more is flown
                    model = model.with_controls(new)
            except FlightEnded as exc:
                ended = outcome(exc.status, exc.wingbeat, exc.reason)
                break
            except InputError as exc:  # the controller asked for wings the model cannot play
                ended = outcome("left_envelope", i + 1, str(exc))
                break
    n_flown = len(controls_used)
    # The last sample (end of the last wingbeat) closes the record: its phase is a reversal.
    j_end = np.array([0])
    with np.errstate(all="ignore"):
        w_end = model.aero_wrench(j_end, X[:, 7:10], X[:, 10:13])
        f_end = _full_wrench(model, j_end, X, w_end)
    if not (np.all(np.isfinite(w_end)) and np.all(np.isfinite(f_end))):  # cannot happen for a finite state; kept finite regardless
        w_end, f_end = np.zeros_like(w_end), np.zeros_like(f_end)
    wrench.append(w_end)
    full.append(f_end)
    for s in SIDES:
        angles[s].append(np.stack([model.tables[s]["phi"][j_end], model.tables[s]["psi"][j_end]], axis=1))
    state = np.array(states)
    t = np.arange(state.shape[0]) * h
    return FlightRun(
        t_s=t,
        state=state,
        state8=FlightModel.state8(state),
        wing_angles_rad={s: np.concatenate(angles[s]) for s in SIDES},
        aero_wrench_body=np.concatenate(wrench),
        beat_index=np.arange(n_flown + 1) * N,
        controls=controls_used,
        perturbation=dx,
        trim_state8=trimmed.state8.copy(),
        meta={"species": model.species.name, "steps_per_wingbeat": N, "freq_hz": model.freq_hz},
        outcome=ended,
        aero_wrench_full_body=np.concatenate(full),
    )


def _full_wrench(model: FlightModel, j, X, aero0) -> np.ndarray:
    """(K,6) the whole aerodynamic load about O in B: ``aero0`` (at zero body acceleration) plus the
    added mass's reaction to the body's acceleration, ``G(t) [V̇, ω̇]`` (model docstring)."""
    acc = model.rhs(j, X)[:, 7:13]
    G = model.added_mass_matrix[j]
    return aero0 + np.einsum("kij,kj->ki", G, acc)


#: Above these a flight asks for ``--yes`` before it starts (issue 24): wall time [s], disk [bytes].
COST_THRESHOLDS = {"time_s": 3600.0, "disk_bytes": 10e9}
#: Cost of one evaluation of the flight model for one insect at 40 strips [s], with its step's
#: bookkeeping, measured on the project's 2-core machine with the fused evaluation
#: (flight/fused.py; benchmarks/bench_flight.py: ~61 µs a call under load, 30 wingbeats of
#: 128 evaluations in ~0.3 s): the larger figure, rounded up, so the estimate errs long.
_S_PER_EVALUATION = 0.1e-3
#: The same for each flight of a large batch (the ensemble, the region of attraction), whose
#: cost is its arithmetic: 256 flights × 5 wingbeats took ~1.6 s (~10 µs a flight and call).
_S_PER_BATCHED_FLIGHT_EVALUATION = 12e-6
#: Bytes of MCAP log per RK4 step (one ``/flight/state`` message, zstd): measured on a 30-wingbeat
#: log of the fly (tests/test_flight.py writes one), rounded up.
_BYTES_PER_LOGGED_STEP = 600


def estimate_flight_cost(n_wingbeats: int, steps_per_wingbeat: int, n_strips: int = 40, n_flights: int = 1, logged: bool = False, closed_loop: bool = False) -> dict:
    """Estimated wall time [s] and disk [bytes] of a flight command, before any work: RK4's four
    evaluations per step, linear in strips and, for large batches, in flights, plus a model rebuild per
    wingbeat in closed loop; the log one state message per step. ``over``: the thresholds passed."""
    evals = 4.0 * n_wingbeats * steps_per_wingbeat
    per_eval = max(_S_PER_EVALUATION, n_flights * _S_PER_BATCHED_FLIGHT_EVALUATION) * max(n_strips, 1) / 40.0
    t = evals * per_eval + (n_wingbeats * n_flights * 0.01 if closed_loop else 0.0)
    disk = n_wingbeats * steps_per_wingbeat * _BYTES_PER_LOGGED_STEP if logged else 0.0
    over = [k for k, v in (("time_s", t), ("disk_bytes", disk)) if v > COST_THRESHOLDS[k]]
    return {"time_s": t, "disk_bytes": disk, "over": over}
