"""Many free flights at once: one vectorised RK4 step over a batch of insects, each with its own wings.

The flight model (``model.FlightModel``) already evaluates a batch of states under one set of
controls. A closed loop, a region-of-attraction sweep or a parameter spread needs each flight to
play its *own* wing kinematics. :func:`stacked_model` makes one model whose phase tables (wing
frames, mass sums, the inverse mass matrix with the added mass) hold B sets of controls one after
the other along the phase axis, so row b at phase j reads table row ``b·2N + j``: the model's own
``rhs(j, X)`` with a per-row phase index then advances all B flights through the same numpy calls
(:func:`rk4_step_rows`). Identical controls are tabulated once.

:func:`fly_ensemble` flies B flights for N wingbeats, each from its own perturbed trim state,
open loop (every flight the trim's controls: the model's shared tables) or in closed loop with a
per-wingbeat batch controller (``closed_loop.CommandLoop``: latency and saturation per flight).
Each flight carries the outcome schema of ``simulate.outcome``: a flight whose state turns
non-finite or leaves the envelope (the body tilted past 90°) is frozen at its last good
wingbeat and the others fly on. Only the wingbeat-start states are kept (B × (N+1) × 8), so
memory is that of the batch, not of the samples.

The single-flight path (``simulate.simulate_flight``) and this one fly the same model; the
test suite checks that they agree to round-off.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import numpy as np

from robowing.flight.hover import HoverTrim, normalise_quaternions
from robowing.flight.model import STATE8, FlightModel, _phase_tables, _wing_points, rigid_wing_mass_sums, skew
from robowing.kinematics.config import InputError, require_range
from robowing.kinematics.trajectory import SIDES

__all__ = ["rigid_wing_mass_sums", "stacked_model", "rk4_step_rows", "fly_wingbeat_rows", "EnsembleRun", "fly_ensemble", "ensemble_report", "BLOCK", "tilt_past_vertical", "parse_spread", "spread_perturbations"]


def stacked_model(model: FlightModel, controls_list) -> tuple[FlightModel, np.ndarray]:
    """(model, row_base) for the flights' controls ``controls_list`` (B ``FlightControls``):
    a copy of ``model`` whose phase tables are the distinct controls' tables end to end, and
    ``row_base`` (B,) the first table row of each flight (add the phase index j in [0, 2N))."""
    P = model.n_phase
    keys, index = {}, []
    for c in controls_list:
        index.append(keys.setdefault(c, len(keys)))
    distinct = list(keys)
    # The species' own wing motion (measured kinematics, stroke-plane angle) under each flight's
    # controls, as FlightModel builds its tables; each checks its waveforms.
    sp = model.species
    tables = [_phase_tables(c, model.freq_hz, model.t_hat, sp.kinematics, sp.stroke_plane_angle_rad) for c in distinct]
    m = copy.copy(model)
    m.controls = distinct[0]
    m.tables = {s: {k: np.concatenate([t[s][k] for t in tables]) for k in tables[0][s]} for s in SIDES}
    _, m_pts, pos_pts = _wing_points(model.wing, model.n_strips)
    sums = rigid_wing_mass_sums(m.tables, model.body.hinge_body_m, m_pts, pos_pts)
    m.S = model.body.first_moment_kg_m + sums["S"]
    m.Sd, m.Sdd, m.C, m.H, m.h_rel = sums["Sd"], sums["Sdd"], sums["C"], sums["H"], sums["h_rel"]
    m.J = model.body.inertia_O_kg_m2 + sums["J"]
    n_rows = P * len(distinct)
    M6 = np.zeros((n_rows, 6, 6))
    M6[:, :3, :3] = m.mass_kg * np.eye(3)
    M6[:, :3, 3:] = -skew(m.S)
    M6[:, 3:, :3] = skew(m.S)
    M6[:, 3:, 3:] = m.J
    m.mass_matrix = M6
    m.n_phase = n_rows  # the added-mass tables are built over every row
    m.added_mass_matrix = m._added_mass_matrix() if "added_mass" in m.components else np.zeros_like(M6)
    m.n_phase = P
    m.mass_matrix_inv = np.linalg.inv(M6 - m.added_mass_matrix)
    m._R = np.stack([m.tables[s]["R"] for s in SIDES])
    m._w = np.stack([m.tables[s]["w"] for s in SIDES])
    m._wd = np.stack([m.tables[s]["wd"] for s in SIDES])
    if model.wake_flow is not None:
        m.wake_flow = {s: tuple(np.tile(np.asarray(x), (len(distinct), 1)) for x in model.wake_flow[s]) for s in SIDES}
    return m, np.asarray(index, dtype=np.int64) * P


def rk4_step_rows(model: FlightModel, row_base, k: int, X: np.ndarray, h: float) -> np.ndarray:
    """RK4 step k of a wingbeat (phase 2k → 2k+2) for the batch ``X`` (B,13), row b reading the
    tables at ``row_base[b]`` (:func:`stacked_model`; None: the model's shared tables)."""
    P = model.n_phase
    j0, j1, j2 = (2 * k) % P, (2 * k + 1) % P, (2 * k + 2) % P
    if row_base is None:
        f = model.rhs
    else:
        def f(j, Y):
            return model.rhs(row_base + j, Y)
    k1 = f(j0, X)
    k2 = f(j1, X + (0.5 * h) * k1)
    k3 = f(j1, X + (0.5 * h) * k2)
    k4 = f(j2, X + h * k3)
    return normalise_quaternions(X + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))


def fly_wingbeat_rows(model: FlightModel, controls_list, X: np.ndarray) -> np.ndarray:
    """One wingbeat of the batch ``X`` (B,13), each row under its own ``controls_list[b]`` (or
    all under ``model``'s controls when ``controls_list`` is None)."""
    if controls_list is None:
        m, base = model, None
    else:
        m, base = stacked_model(model, controls_list)
    N = model.steps_per_wingbeat
    h = model.period_s / N
    for k in range(N):
        X = rk4_step_rows(m, base, k, X, h)
    return X


def tilt_past_vertical(x8) -> np.ndarray:
    """(B,) True where the body's z axis points above the horizon (cos φ cos θ ≤ 0): the insect
    has turned past 90° from upright, outside the hover the model is trimmed and designed for."""
    x8 = np.atleast_2d(x8)
    return np.cos(x8[:, 6]) * np.cos(x8[:, 7]) <= 0.0


@dataclass(frozen=True)
class EnsembleRun:
    """B flights of N wingbeats.

    ``beats8`` (N+1, B, 8) the 8 states at each wingbeat start over ``STATE8`` (a flight that
    ended early repeats its last good state; ``flown`` says how far it got); ``perturbations``
    (B, 8); ``trim_state8`` (8,); ``outcomes`` B dicts (``simulate.outcome``); ``flown`` (B,)
    wingbeats flown; ``offsets_rad`` (N, B, m) the offsets each wingbeat flew (closed loop;
    None open loop); ``saturated`` (B, m) wingbeats whose command was clipped per input (closed
    loop), ``timings_s``."""

    beats8: np.ndarray
    perturbations: np.ndarray
    trim_state8: np.ndarray
    outcomes: list
    flown: np.ndarray
    offsets_rad: np.ndarray | None = None
    saturated: np.ndarray | None = None
    inputs: tuple = ()
    timings_s: dict = field(default_factory=dict)

    @property
    def deviation8(self) -> np.ndarray:
        """(N+1, B, 8) departure from the periodic orbit at each wingbeat start."""
        return self.beats8 - self.trim_state8


#: Flights per vectorised block: the per-flight cost of the model's numpy calls is lowest for
#: batches of a few hundred (cache-sized arrays; benchmarks/bench_flight.py).
BLOCK = 256


def fly_ensemble(trimmed: HoverTrim, perturbations, n_wingbeats: int, loop=None, workers: int = 1, block: int = BLOCK) -> EnsembleRun:
    """Fly B flights from ``trimmed.state8 + perturbations`` (B, 8) for ``n_wingbeats``.

    ``loop``: None (open loop: the trim's controls) or a ``closed_loop.CommandLoop``: after each
    wingbeat it reads the B states and gives each flight its offsets for the next wingbeat (the
    first wingbeat flies the trim, as in ``simulate_flight``'s hook). The flights go in blocks of
    ``block``, each block one batch through the vectorised step; ``workers`` > 1 flies the blocks
    in that many processes. The flights are independent, so the result does not depend on either.
    """
    dX = np.atleast_2d(np.asarray(perturbations, dtype=float))
    require_range("workers", workers, 1, 64)
    require_range("block", block, 1, 100000)
    t0 = time.perf_counter()
    chunks = [dX[i : i + int(block)] for i in range(0, dX.shape[0], int(block))]
    if int(workers) > 1 and len(chunks) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=int(workers)) as pool:
            parts = list(pool.map(_fly_block, [trimmed] * len(chunks), chunks, [n_wingbeats] * len(chunks), [loop] * len(chunks)))
    else:
        parts = [_fly_block(trimmed, c, n_wingbeats, loop) for c in chunks]
    if len(parts) == 1:
        out = parts[0]
    else:
        cat = lambda xs, axis: None if xs[0] is None else np.concatenate(xs, axis=axis)  # noqa: E731
        out = EnsembleRun(
            cat([p.beats8 for p in parts], 1),
            cat([p.perturbations for p in parts], 0),
            parts[0].trim_state8,
            [o for p in parts for o in p.outcomes],
            cat([p.flown for p in parts], 0),
            cat([p.offsets_rad for p in parts], 1),
            cat([p.saturated for p in parts], 0),
            parts[0].inputs,
            {"tables": sum(p.timings_s["tables"] for p in parts)},
        )
    out.timings_s.update({"total": time.perf_counter() - t0, "workers": int(workers), "block": int(block)})
    return out


def _fly_block(trimmed: HoverTrim, perturbations, n_wingbeats: int, loop=None) -> EnsembleRun:
    """:func:`fly_ensemble` for one block of flights, all in one batch."""
    from robowing.flight.closed_loop import offset_controls
    from robowing.flight.simulate import outcome
    from robowing.kinematics.wing_control import pair_controls

    require_range("wingbeats", n_wingbeats, 1, 100000)
    n = int(n_wingbeats)
    dX = np.atleast_2d(np.asarray(perturbations, dtype=float))
    if dX.shape[1] != 8 or not np.all(np.isfinite(dX)):
        raise InputError(f"perturbations: need finite (B, 8) over {STATE8}, got shape {dX.shape}")
    B = dX.shape[0]
    model = trimmed.model
    t0 = time.perf_counter()
    X = model.state13(trimmed.state8 + dX)
    beats = np.empty((n + 1, B, 8))
    beats[0] = FlightModel.state8(X)
    active = np.ones(B, dtype=bool)
    flown = np.zeros(B, dtype=np.int64)
    outcomes = [outcome() for _ in range(B)]
    inputs = tuple(loop.inputs) if loop is not None else ()
    offsets = np.zeros((n, B, len(inputs))) if loop is not None else None
    state = loop.start(B) if loop is not None else None
    controls = [model.controls] * B
    t_build = 0.0
    for i in range(n):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            beats[i + 1 :] = beats[i]  # every flight has ended: hold their last states
            break
        tb = time.perf_counter()
        same = loop is None or all(controls[b] is model.controls for b in idx)
        if same:
            m, base = model, None
        else:
            m, base = stacked_model(model, [controls[b] for b in idx])
        t_build += time.perf_counter() - tb
        N = model.steps_per_wingbeat
        h = model.period_s / N
        Y = X[idx]
        with np.errstate(all="ignore"):  # a runaway overflows inside the step; the check below ends it
            for k in range(N):
                Y = rk4_step_rows(m, base, k, Y, h)
        bad = ~np.all(np.isfinite(Y), axis=1)
        for r in np.flatnonzero(bad):
            b = idx[r]
            outcomes[b] = outcome("non_finite", i, f"the state became non-finite during wingbeat {i}")
            active[b] = False
        good = idx[~bad]
        X[good] = Y[~bad]
        flown[good] = i + 1
        beats[i + 1] = beats[i]
        beats[i + 1, good] = FlightModel.state8(X[good])
        if loop is None or i == n - 1:
            continue
        tilted = good[tilt_past_vertical(beats[i + 1, good])]
        for b in tilted:
            outcomes[b] = outcome("left_envelope", i + 1, "the body tilted past 90 deg from upright (outside the hover the model and the design are for)")
            active[b] = False
        live = np.flatnonzero(active)
        U = loop.step(state, beats[i + 1, live], rows=live)
        offsets[i + 1, live] = U
        for r, b in enumerate(live):
            try:
                controls[b] = model.controls if not np.any(U[r]) else offset_controls(model.controls, *pair_controls(U[r], inputs))
            except InputError as exc:
                outcomes[b] = outcome("left_envelope", i + 1, str(exc))
                active[b] = False
    timings = {"total": time.perf_counter() - t0, "tables": t_build}
    return EnsembleRun(beats, dX, trimmed.state8.copy(), outcomes, flown, offsets, None if loop is None else state.saturated.copy(), inputs, timings)


def parse_spread(text: str | None) -> np.ndarray:
    """``"phi_deg=10,u=0.01"`` -> (8,) standard deviations over ``STATE8`` in SI (``--perturb``'s
    grammar: each state once, ``_deg`` for φ, θ); every value ≥ 0."""
    from robowing.flight.simulate import parse_perturbation

    sd = parse_perturbation(text.replace("--perturb", "") if text else text) if text else np.zeros(8)
    if np.any(sd < 0):
        raise InputError(f"--perturb-spread {text!r}: standard deviations must be >= 0")
    return sd


def spread_perturbations(center, sd, n: int, seed: int = 0) -> np.ndarray:
    """(n, 8) perturbations ``center + sd · N(0, 1)``, drawn from ``numpy.random.default_rng(seed)``
    (reproducible from the seed)."""
    require_range("--ensemble", n, 1, 100000)
    rng = np.random.default_rng(seed)
    return np.asarray(center, float)[None] + np.asarray(sd, float)[None] * rng.standard_normal((int(n), 8))


def ensemble_report(e: EnsembleRun, scales, spread=None, seed: int = 0) -> dict:
    """JSON of an ensemble (``robowing flight --ensemble N``): the outcome counts, each flight's
    outcome, the scaled deviation ‖δx / scale‖ at the start and end (percentiles over the flights
    that flew every wingbeat), the saturated wingbeats in closed loop, the timings."""
    from robowing.flight.simulate import OUTCOMES

    scales = np.asarray(scales, float)
    N = e.beats8.shape[0] - 1
    full = e.flown == N
    d0 = np.linalg.norm(e.deviation8[0] / scales, axis=1)
    d1 = np.linalg.norm(e.deviation8[-1] / scales, axis=1)

    def pct(x):
        return {"median": float(np.median(x)), "p90": float(np.percentile(x, 90)), "max": float(np.max(x))} if x.size else {"median": None, "p90": None, "max": None}

    out = {
        "flights": int(e.perturbations.shape[0]),
        "wingbeats": int(N),
        "closed_loop": e.offsets_rad is not None,
        "spread_sd": None if spread is None else dict(zip(STATE8, np.asarray(spread, float).tolist())),
        "seed": int(seed),
        "outcomes": {k: int(sum(o["status"] == k for o in e.outcomes)) for k in OUTCOMES},
        "flight_outcomes": [o for o in e.outcomes],
        "initial_scaled_deviation": pct(d0),
        "final_scaled_deviation": pct(d1[full]),
        "scale": dict(zip(STATE8, scales.tolist())),
        "timings_s": e.timings_s,
    }
    if e.saturated is not None:
        out["saturated_wingbeats"] = {"by_input_total": dict(zip(e.inputs, e.saturated.sum(axis=0).tolist())), "flights_with_any": int(np.sum(np.any(e.saturated > 0, axis=1)))}
    return out
