"""The hover loop as shipped (docs/control.md §5): designed on the wingbeat map, latency, limits,
margins, the flight outcome and the batched ensemble.

The margins are checked against closed forms of scalar loops (not the code's own conventions);
the nonlinear checks use a coarse fly (16 RK4 steps per wingbeat, 10 strips): the trim and the
design are that model's own, so the statements tested are the same.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from robowing.flight.lqr import LQR_INPUTS, ActuatorLimits, WingbeatDesign, closed_loop_matrix, delay_margin, gain_margins, latency_plant, wingbeat_design
from robowing.kinematics.config import InputError

STEPS, STRIPS = 16, 10


def _scalar_design(a: float, b: float, k: float, latency: int) -> tuple[np.ndarray, np.ndarray, WingbeatDesign]:
    """State 0 of 8 is x_{k+1} = a x_k + b u (the other seven decay at 0.1), u = −k x."""
    Jx = np.diag([a] + [0.1] * 7)
    Ju = np.zeros((8, 1))
    Ju[0, 0] = b
    K = np.zeros((1, 8 + latency))
    K[0, 0] = k
    d = WingbeatDesign("map", ("u",), latency, Jx, Ju, K, np.eye(8), np.eye(1), np.ones(8), np.ones(1), 1.0)
    return Jx, Ju, d


def test_latency_plant_plays_each_command_L_wingbeats_late():
    rng = np.random.default_rng(1)
    Ad, Bd = rng.normal(size=(3, 3)) * 0.3, rng.normal(size=(3, 2))
    L = 2
    A, B = latency_plant(Ad, Bd, L)
    c = rng.normal(size=(6, 2))
    z = np.zeros(3 + L * 2)
    x = np.zeros(3)
    for k in range(6):
        z = A @ z + B @ c[k]
        x = Ad @ x + (Bd @ c[k - L] if k >= L else 0.0)
        np.testing.assert_allclose(z[:3], x, atol=1e-12)


def test_gain_margins_of_a_scalar_loop_are_its_closed_form():
    # pole a − g b k: |pole| = 1 at g = (a − 1)/(b k) and (a + 1)/(b k)
    a, b, k = 1.2, 1.0, 0.7
    Jx, Ju, d = _scalar_design(a, b, k, 0)
    g = gain_margins(Jx, Ju, d)
    assert g["lower"] == pytest.approx((a - 1) / (b * k), rel=1e-6)
    assert g["upper"] == pytest.approx((a + 1) / (b * k), rel=1e-6)


def test_delay_margin_of_a_delayed_integrator_is_its_closed_form():
    # x+ = x − kb x_{k−D}: stable iff kb < 2 sin(π / (2 (2D + 1))) — 1 for D = 1, 0.618 for D = 2, 0.445 for D = 3
    Jx, Ju, d = _scalar_design(1.0, 1.0, 0.5, 1)
    dm = delay_margin(Jx, Ju, d, max_extra=4)
    assert dm["wingbeats"] == 1
    rho = dm["largest_multiplier_modulus_by_extra_delay"]
    assert rho[1] < 1.0 < rho[2]
    assert 2 * math.sin(math.pi / 10) > 0.5 > 2 * math.sin(math.pi / 14)  # the closed form's verdict for D = 2, 3


@pytest.fixture(scope="module")
def fly():
    from robowing.flight.closed_loop import map_jacobians
    from robowing.flight.hover import trim
    from robowing.flight.model import FlightModel
    from robowing.rig.species import load_species

    tr = trim(FlightModel(load_species("drosophila"), steps_per_wingbeat=STEPS, n_strips=STRIPS))
    Jx, Ju = map_jacobians(tr, LQR_INPUTS)
    m = tr.model
    d = wingbeat_design("map", Jx, Ju, LQR_INPUTS, m.reference_speed_m_s, m.freq_hz, latency=1)
    return tr, Jx, Ju, d


def test_map_design_holds_the_nonlinear_hover_with_one_wingbeat_of_latency(fly):
    from robowing.flight.closed_loop import CommandLoop, command_loop_floquet

    tr, Jx, Ju, d = fly
    assert np.max(np.abs(np.linalg.eigvals(Jx))) > 1.0  # unstable without control
    fq, M = command_loop_floquet(tr, CommandLoop(d, tr.state8))
    assert M.shape == (8 + 4, 8 + 4)
    rho_nl = np.max(np.abs(fq.multipliers))
    assert rho_nl < 1.0
    # the linear closed-loop map on (J_x, J_u) is the nonlinear map's linearisation
    assert rho_nl == pytest.approx(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(Jx, Ju, d)))), abs=1e-4)


def test_a_fast_design_that_ignores_its_latency_goes_unstable_and_one_that_designs_it_in_holds(fly):
    from robowing.flight.lqr import BrysonMaxima

    tr, Jx, Ju, _ = fly
    m = tr.model
    fast = BrysonMaxima()  # the averaged design's weights: 2 deg, 2 deg per wingbeat, 4 deg inputs
    d0 = wingbeat_design("map", Jx, Ju, LQR_INPUTS, m.reference_speed_m_s, m.freq_hz, latency=0, maxima=fast)
    d1 = wingbeat_design("map", Jx, Ju, LQR_INPUTS, m.reference_speed_m_s, m.freq_hz, latency=1, maxima=fast)
    rho = lambda M: np.max(np.abs(np.linalg.eigvals(M)))  # noqa: E731
    assert rho(closed_loop_matrix(Jx, Ju, d0)) < 1.0 < rho(closed_loop_matrix(Jx, Ju, d0, extra_delay=1))
    assert rho(closed_loop_matrix(Jx, Ju, d1)) < 1.0


def test_commands_saturate_at_their_limits_and_rate_and_are_counted(fly):
    from robowing.flight.closed_loop import CommandLoop

    tr, _, _, d = fly
    lim = ActuatorLimits()
    loop = CommandLoop(d, tr.state8, lim)
    st = loop.start(1)
    x = tr.state8.copy()
    x[6] += math.radians(80.0)  # a large roll asks for far more than the limits
    lo, rate = lim.for_inputs(d.inputs)
    prev = np.zeros(len(d.inputs))
    for _ in range(4):
        loop.step(st, x[None])
        c = st.previous[0]
        assert np.all(np.abs(c) <= lo + 1e-15) and np.all(np.abs(c - prev) <= rate + 1e-15)
        prev = c.copy()
    assert st.saturated_any[0] >= 1 and st.saturated[0, d.inputs.index("stroke_amplitude_diff")] >= 2


def test_the_ensemble_flies_what_the_single_flight_flies(fly):
    from robowing.flight.closed_loop import CommandLoop, loop_hook
    from robowing.flight.ensemble import fly_ensemble
    from robowing.flight.simulate import simulate_flight

    tr, _, _, d = fly
    lim = ActuatorLimits()
    P = np.zeros((2, 8))
    P[0, 6] = math.radians(20.0)
    P[1, [0, 1]] = 0.02
    e = fly_ensemble(tr, P, 6, CommandLoop(d, tr.state8, lim))
    for b in range(2):
        loop = CommandLoop(d, tr.state8, lim)
        run = simulate_flight(tr, P[b], 6, loop_hook(tr, loop, loop.start(1), None, 6))
        np.testing.assert_allclose(e.beats8[:, b], run.beats8, rtol=0, atol=1e-9)
    assert all(o["status"] == "ok" for o in e.outcomes)


def test_a_runaway_flight_ends_non_finite_with_no_nan_and_no_warning(fly):
    from robowing.flight.simulate import simulate_flight

    tr = fly[0]
    dx = np.zeros(8)
    dx[0] = 1e3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = simulate_flight(tr, dx, 3)
    assert run.outcome["status"] == "non_finite" and run.outcome["wingbeat"] == 0
    for a in (run.state, run.aero_wrench_body, run.aero_wrench_full_body):
        assert np.all(np.isfinite(a))
    from robowing.flight.ensemble import fly_ensemble

    P = np.zeros((2, 8))
    P[0] = dx  # one runaway beside one good flight: the good one flies on
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        e = fly_ensemble(tr, P, 3)
    assert [o["status"] for o in e.outcomes] == ["non_finite", "ok"] and e.flown.tolist() == [0, 3]
    assert np.all(np.isfinite(e.beats8))


def test_the_full_aerodynamic_load_balances_the_weight_over_a_trimmed_wingbeat(fly):
    """Averaged over the periodic orbit the body's momentum does not change, so the whole
    aerodynamic force balances gravity (the wings' inertial terms average out); the load at zero
    body acceleration leaves the added mass's reaction out and misses it."""
    from robowing.flight.simulate import simulate_flight

    tr = fly[0]
    m = tr.model
    run = simulate_flight(tr, np.zeros(8), 1)
    from robowing.kinematics.frames import quat_to_matrix

    g_B = m.g_m_s2 * quat_to_matrix(run.state[:-1, 3:7])[:, 2, :]
    weight = m.mass_kg * m.g_m_s2
    full = np.mean(run.aero_wrench_full_body[:-1, :3] + m.mass_kg * g_B, axis=0)
    zero_acc = np.mean(run.aero_wrench_body[:-1, :3] + m.mass_kg * g_B, axis=0)
    assert np.linalg.norm(full) < 2e-3 * weight
    assert np.linalg.norm(zero_acc) > np.linalg.norm(full)


def test_duplicate_perturbation_keys_are_refused():
    from robowing.flight.simulate import parse_perturbation

    with pytest.raises(InputError, match="phi"):
        parse_perturbation("phi=0.1,phi_deg=3")
    with pytest.raises(InputError, match="once"):
        parse_perturbation("u=0.1,u=0.2")


def test_a_flight_over_the_cost_threshold_needs_yes(capsys):
    from robowing.cli import main

    from robowing.flight.simulate import estimate_flight_cost

    # The longest single flight (the range's end) is estimated under the threshold; a large
    # ensemble of it is not, and is refused before anything is flown.
    assert not estimate_flight_cost(100000, 32)["over"]
    assert main(["flight", "--wingbeats", "100000", "--ensemble", "300"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--yes" in err[0] and "h" in err[0]


def test_cli_hawkmoth_yaw_upset_ends_with_an_outcome_not_exit_2(capsys):
    import json

    from robowing.cli import main

    argv = ["flight", "--species", "hawkmoth", "--control", "lqr", "--wingbeats", "6", "--steps", "8", "--no-virtual", "--perturb", "r=5.22", "--json"]
    assert main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    c = rep["closed_loop"]
    assert c["flight"]["outcome"]["status"] in ("ok", "left_envelope", "non_finite")
    assert set(c["designs"]) == {"map", "averaged"} and c["latency_wingbeats"] == 1
    assert "upper" in c["gain_margin"] and "wingbeats" in c["delay_margin"]
    assert rep["flight"]["outcome"]["status"] in ("ok", "non_finite")


def test_cli_runaway_flight_writes_strict_json_with_its_outcome(capsys):
    import json

    from robowing.cli import main

    def refuse(token):
        raise AssertionError(f"non-finite {token} in the JSON")

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert main(["flight", "--perturb", "u=1e3", "--wingbeats", "2", "--steps", "8", "--no-virtual", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out, parse_constant=refuse)
    assert rep["flight"]["outcome"] == {"status": "non_finite", "wingbeat": 0, "reason": rep["flight"]["outcome"]["reason"]}


def test_cli_ensemble_flies_a_seeded_spread(capsys):
    import json

    from robowing.cli import main

    argv = ["flight", "--ensemble", "5", "--perturb-spread", "phi_deg=5,u=0.01", "--seed", "3", "--wingbeats", "2", "--steps", "8", "--no-virtual", "--json"]
    assert main(argv) == 0
    e = json.loads(capsys.readouterr().out)["ensemble"]
    assert e["flights"] == 5 and sum(e["outcomes"].values()) == 5 and e["seed"] == 3
    assert e["spread_sd"]["phi"] == pytest.approx(math.radians(5.0))
    assert main([*argv[:1], "--perturb-spread", "phi_deg=5"]) == 2  # a spread needs --ensemble


def test_rigid_wing_mass_moments_give_the_point_sums(fly):
    """The ensemble's tables sum the wing's mass from its moments (M0, s, I rotated); the flight
    model sums its mass points one by one — two formulations of the same sums."""
    from robowing.flight.ensemble import rigid_wing_mass_sums
    from robowing.flight.model import _wing_mass_sums, _wing_points
    from robowing.kinematics.wing_control import WingControl

    from robowing.flight.closed_loop import offset_controls

    tr = fly[0]
    m = tr.model.with_controls(offset_controls(tr.model.controls, WingControl.from_deg(stroke_amplitude_deg=7.0, alpha_split_deg=4.0), WingControl()))
    _, mp, pp = _wing_points(m.wing, m.n_strips)
    a = _wing_mass_sums(m.tables, m.body.hinge_body_m, mp, pp)
    b = rigid_wing_mass_sums(m.tables, m.body.hinge_body_m, mp, pp)
    for k in a:
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-12 * np.max(np.abs(a[k])))


def test_recovery_counts_from_the_last_wingbeat_outside_the_tolerance(tmp_path):
    from robowing.flight.figures import reach_figure
    from robowing.flight.reach import recovery_times

    n = 200.0
    dev = np.zeros((11, 3, 8))
    dev[:5, 0, 6] = math.radians(10.0)  # roll back inside 2 deg from wingbeat 5 on
    dev[:, 1, 7] = math.radians(3.0)  # pitch never inside
    dev[3, 2, 3] = 2 * math.radians(2.0) * n  # a roll-rate blip at wingbeat 3 only
    rec = recovery_times(dev, np.array([10, 10, 10]), n)
    assert rec.tolist() == [5, -1, 4]
    assert recovery_times(dev, np.array([9, 10, 10]), n)[0] == -1  # ended early: not recovered
    reach = {
        "wingbeats": 10,
        "axes": {"roll": {"unit": "deg", "flights": [{"value": 5.0, "recovery_wingbeats": 3}, {"value": 30.0, "recovery_wingbeats": None}]}},
        "grid": {"roll_deg": [0.0, 30.0], "pitch_deg": [0.0], "recovery_wingbeats": [[0], [None]]},
    }
    paths = reach_figure(reach, tmp_path)
    assert [p.suffix for p in paths] == [".png", ".svg"] and all(p.stat().st_size > 1000 for p in paths)


def test_yes_goes_ahead_with_one_warning_line(capsys):
    from argparse import Namespace

    from robowing.cli.flight_command import _check_cost

    args = Namespace(wingbeats=100000, steps=32, ensemble=300, out="x.mcap", save=None, control="none", yes=True)
    _check_cost(args)  # no exception: the flight would go ahead
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "GB" in err[0]
    _check_cost(Namespace(wingbeats=30, steps=32, ensemble=None, out=None, save=None, control="lqr", yes=False))  # small: silent
    assert capsys.readouterr().err == ""


def test_designing_the_latency_in_keeps_the_delay_free_multipliers_plus_zeros(fly):
    """With the commands in flight in the state and no weight on them, the optimal loop acts on
    the predicted state: its multipliers are the delay-free design's and L·m zeros (the discrete
    finite-spectrum assignment; e.g. Åström & Wittenmark, Computer-Controlled Systems, ch. 11)."""
    tr, Jx, Ju, d1 = fly
    m = tr.model
    d0 = wingbeat_design("map", Jx, Ju, LQR_INPUTS, m.reference_speed_m_s, m.freq_hz, latency=0)
    mu0 = np.sort(np.abs(np.linalg.eigvals(closed_loop_matrix(Jx, Ju, d0))))
    mu1 = np.sort(np.abs(np.linalg.eigvals(closed_loop_matrix(Jx, Ju, d1))))
    np.testing.assert_allclose(mu1[-8:], mu0, atol=1e-6)
    assert np.all(mu1[:-8] < 1e-4)


@pytest.mark.parametrize(
    "cli, api, named",
    [
        (["--wingbeats", "0"], {"wingbeats": 0}, ("--wingbeats = 0", "wingbeats = 0")),
        (["--steps", "5000"], {"steps": 5000}, ("--steps = 5000", "steps = 5000")),
        (["--latency-wingbeats", "9"], {"latency_wingbeats": 9}, ("--latency-wingbeats = 9", "latency_wingbeats = 9")),
        (["--ensemble", "0"], {"ensemble": 0}, ("--ensemble = 0", "ensemble = 0")),
        (["--reach"], {"reach": True}, ("--reach: needs --control lqr", "reach: needs control lqr")),
    ],
)
def test_the_command_and_the_api_refuse_the_same_flights_each_in_its_own_spelling(capsys, cli, api, named):
    """One validator (``api.flights.check_flight_options``) serves ``robowing flight``, which runs
    it before its cost estimate, and ``robowing.fly``: the same values refused, one line each."""
    import robowing
    from robowing.cli import main

    assert main(["flight", *cli]) == 2
    err = capsys.readouterr().err.strip()
    assert named[0] in err and "\n" not in err
    with pytest.raises(InputError) as exc:
        robowing.fly(**api)
    assert str(exc.value).startswith(named[1]) and "\n" not in str(exc.value)
    assert main(["flight", "--wingbeats", "10000000", "--yes"]) == 2  # the range, before any estimate
    assert "--wingbeats = 10000000: allowed range" in capsys.readouterr().err


def test_a_stacked_ensemble_plays_the_species_own_wing_motion():
    """The closed-loop ensemble's stacked tables are the flight model's own for the same
    controls, measured kinematics and stroke-plane angle included (they were sinusoids at the
    species' amplitude before: a closed-loop ensemble with --kinematics measured flew those)."""
    from robowing.flight.ensemble import stacked_model
    from robowing.flight.model import FlightModel
    from robowing.rig.species import load_species

    model = FlightModel(load_species("drosophila").with_kinematics("measured"), steps_per_wingbeat=8, n_strips=8)
    stacked, rows = stacked_model(model, [model.controls, model.controls])
    assert list(rows) == [0, 0]
    for side in model.tables:
        for key, table in model.tables[side].items():
            np.testing.assert_allclose(stacked.tables[side][key], table, rtol=0, atol=1e-15, err_msg=f"{side} {key}")
