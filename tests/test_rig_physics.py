"""The virtual rig obeys the physics: symmetry, damping, linearity, scaling, mirror procedure."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import play_pair
from robowing.experiments.condition import RunCondition
from robowing.kinematics.config import InputError
from robowing.kinematics.frames import mirror_wrench
from robowing.kinematics.motion_spec import MotionSpec
from robowing.kinematics.stroke_average import window_mean
from robowing.kinematics.trajectory import build_trajectory
from robowing.rig.apparatus import Apparatus, check_envelope, mirror_back, play_fluids
from robowing.rig.coefficients import Dickinson1999, normal_slope
from robowing.rig.model import AERO_COMPONENTS, COMPONENTS, RigConfig, simulate, simulate_fluids

TORQUE = {"roll": 3, "pitch": 4, "yaw": 5}


def test_mirror_wings_cancel_roll_and_yaw_torque_without_rotation(wing, oil):
    res, mean = play_pair("none", 0.35, 0.0, wing, oil, components=COMPONENTS)
    pair = res.pair()
    scale = np.abs(res.total("right")[:, 3:]).max()
    assert np.abs(pair[:, 3]).max() < 1e-12 * scale  # roll, every instant
    assert np.abs(pair[:, 5]).max() < 1e-12 * scale  # yaw, every instant
    assert np.abs(pair[:, 1]).max() < 1e-12 * np.abs(res.total("right")[:, :3]).max()  # no net side force
    assert abs(mean[4]) < 1e-3 * scale  # pitch: zero on the stroke average only


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
def test_fct_opposes_rotation_and_is_collinear_with_the_axis(axis, wing, oil):
    for sign in (1.0, -1.0):
        _, mean = play_pair(axis, 0.35, sign * 8.0, wing, oil)
        i = TORQUE[axis]
        assert np.sign(mean[i]) == -sign
        others = [j for j in (3, 4, 5) if j != i]
        # Translational-only theory: exactly collinear; the wake model adds a few per cent.
        assert np.all(np.abs(mean[others]) < 0.05 * abs(mean[i]))


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
def test_translational_fct_has_no_cross_axis_torque(axis, wing, oil):
    _, mean = play_pair(axis, 0.35, 8.0, wing, oil, components=("translational",))
    i = TORQUE[axis]
    others = [j for j in (3, 4, 5) if j != i]
    assert np.all(np.abs(mean[others]) < 1e-3 * abs(mean[i]))


def _linear_r2(x, y):
    A = np.stack([x, np.ones_like(x)], axis=1)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    return 1.0 - resid @ resid / np.sum((y - y.mean()) ** 2), coef


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
def test_fct_is_linear_in_omega_and_frequency_over_the_paper_ranges(axis, wing, oil):
    i = TORQUE[axis]
    omegas = np.array([2.0, 8.0, 14.0])
    by_omega = np.array([play_pair(axis, 0.4, w, wing, oil, sample_rate_hz=200)[1][i] for w in omegas])
    freqs = np.array([0.15, 0.30, 0.45])
    by_freq = np.array([play_pair(axis, n, 8.0, wing, oil, sample_rate_hz=200)[1][i] for n in freqs])
    for x, y in ((omegas, by_omega), (freqs, by_freq)):
        r2, (slope, intercept) = _linear_r2(x, y)
        assert r2 > 0.995
        assert slope < 0  # more rotation or faster flapping, more counter-torque
    if axis in ("roll", "yaw"):
        # Proportional, not just linear: FCT / (n ω) constant to 2 %.
        ratio = np.concatenate([by_omega / (0.4 * omegas), by_freq / (freqs * 8.0)])
        assert np.ptp(ratio) < 0.02 * abs(ratio.mean())


def test_fct_obeys_dynamic_similarity(wing, oil):
    """Re-independent coefficients and a convective wake time: FCT(λn, λω) = λ² FCT(n, ω)."""
    torques = []
    for lam in (1.0, 1.6):
        cond = RunCondition("pitch", 0.25 * lam, 8.0 * lam, n_trailing=0, sample_rate_hz=400 * lam)
        spec = cond.motion()
        traj = build_trajectory(spec)
        res = simulate(traj, wing, oil, RigConfig(components=AERO_COMPONENTS))
        torques.append(window_mean(traj.t_s, res.pair()[:, 3:], spec.measured_start_s, spec.measured_end_s) / lam**2)
    assert np.allclose(torques[0], torques[1], rtol=1e-9, atol=1e-12)


def test_added_mass_force_averages_to_zero_for_periodic_motion(wing, oil):
    res, mean = play_pair("none", 0.35, 0.0, wing, oil, components=("added_mass",))
    peak = np.abs(res.total("right")[:, :3]).max()
    traj = res.trajectory
    for side in ("right", "left"):
        m = window_mean(traj.t_s, res.wrench_stroke[side]["added_mass"][:, :3], traj.spec.measured_start_s, traj.spec.measured_end_s)
        assert np.all(np.abs(m) < 1e-4 * peak)


def test_coefficients_equal_the_published_fits():
    cs = Dickinson1999()
    for a_deg in (0.0, 10.0, 30.0, 45.0, 60.0, 89.0):
        a = math.radians(a_deg)
        assert cs.lift(a) == pytest.approx(0.225 + 1.58 * math.sin(math.radians(2.13 * a_deg - 7.20)), abs=1e-12)
        assert cs.drag(a) == pytest.approx(1.92 - 1.55 * math.cos(math.radians(2.04 * a_deg - 9.82)), abs=1e-12)
    # Odd lift, even drag (flat-plate symmetry of the extension).
    assert cs.lift(-0.5) == pytest.approx(-cs.lift(0.5))
    assert cs.drag(-0.5) == pytest.approx(cs.drag(0.5))
    # dC_N/dα at 30° is ≈ 2.89 per radian (EQUATIONS.md), and the analytic slope is the derivative.
    a = math.radians(30.0)
    assert normal_slope(cs, a) == pytest.approx(2.89, abs=0.01)
    h = 1e-6
    cn = lambda x: cs.lift(x) * math.cos(x) + cs.drag(x) * math.sin(x)  # noqa: E731
    assert normal_slope(cs, a) == pytest.approx((cn(a + h) - cn(a - h)) / (2 * h), rel=1e-6)


def test_aerodynamic_loads_scale_with_density_and_gravity_does_not(wing, oil, air):
    spec = RunCondition("roll", 0.35, 8.0, n_trailing=0, sample_rate_hz=200).motion()
    traj = build_trajectory(spec)
    r_oil, r_air = simulate_fluids(traj, wing, [oil, air])
    for c in AERO_COMPONENTS:
        assert np.allclose(r_air.wrench_stroke["right"][c] * oil.density_kg_m3 / air.density_kg_m3, r_oil.wrench_stroke["right"][c])
    assert np.array_equal(r_air.wrench_stroke["right"]["gravity"], r_oil.wrench_stroke["right"]["gravity"])
    assert np.array_equal(r_air.wrench_stroke["right"]["inertia"], r_oil.wrench_stroke["right"]["inertia"])
    # Buoyancy in oil is ρ_oil/ρ_PETG of the weight and opposes it.
    ratio = -r_oil.wrench_stroke["right"]["buoyancy"][:, 2] / r_oil.wrench_stroke["right"]["gravity"][:, 2]
    assert np.allclose(ratio, oil.density_kg_m3 / wing.density_kg_m3)


@pytest.mark.parametrize("axis,omega,vel", [("roll", 8.0, 0.0), ("pitch", -6.0, 0.0), ("yaw", 10.0, 0.0), ("y", 0.0, 0.01)])
def test_mirrored_single_wing_procedure_equals_two_wing_computation(axis, omega, vel, wing, oil):
    spec = RunCondition(axis, 0.35, omega, velocity_m_s=vel, n_trailing=0, sample_rate_hz=200).motion()
    two = simulate(build_trajectory(spec), wing, oil)
    (left_played,) = play_fluids(spec, "left", [oil], wing)
    (right_played,) = play_fluids(spec, "right", [oil], wing)
    assert left_played.mirrored and not right_played.mirrored
    left_back = mirror_back(left_played)
    for c in COMPONENTS:
        scale = np.abs(two.wrench_stroke["left"][c]).max() + 1e-30
        assert np.allclose(left_back[c], two.wrench_stroke["left"][c], rtol=0, atol=1e-10 * scale), c
        assert np.allclose(right_played.wrench_stroke["right"][c], two.wrench_stroke["right"][c], rtol=0, atol=1e-12 * scale)
    assert np.allclose(mirror_wrench(left_back["translational"]), left_played.wrench_stroke["right"]["translational"])


def test_a_tilt_beyond_the_gimbal_is_refused(wing):
    traj = build_trajectory(MotionSpec.from_deg(0.15, "roll", omega_deg_s=20.0, sample_rate_hz=50))
    with pytest.raises(InputError, match="tilt reaches .* allows 45 deg"):
        check_envelope(traj, wing, Apparatus())


def test_a_translation_out_of_the_tank_is_refused(wing):
    traj = build_trajectory(MotionSpec.from_deg(0.2, "z", velocity_m_s=0.08, sample_rate_hz=50))
    with pytest.raises(InputError, match="leaves the tank along its height"):
        check_envelope(traj, wing, Apparatus())


@pytest.mark.parametrize("axis,omega,vel", [("roll", 14.0, 0.0), ("yaw", 10.0, 0.0), ("x", 0.0, 0.05), ("y", 0.0, 0.05)])
def test_the_envelope_check_decides_as_every_outline_point_placed_in_the_lab(axis, omega, vel, wing):
    # check_envelope skips a lab axis the wing cannot reach (origin ± the outline's farthest
    # point); against every outline point placed at every sample by the row-major matrices, in
    # tanks centred on the origin at 1.01 of the wing's reach, and at 0.99 along one axis.
    from robowing.rig.apparatus import _outline_wing

    traj = build_trajectory(MotionSpec.from_deg(0.3, axis, omega_deg_s=omega, velocity_m_s=vel, sample_rate_hz=50))
    assert traj.t_s.size < 4000  # the check then looks at every sample, as this test does
    pts = np.concatenate([_outline_wing(wing), np.zeros((len(_outline_wing(wing)), 1))], axis=1)
    R_wl = np.einsum("tij,tjk->tik", traj.R_stroke_to_lab, traj.wings["right"].R_wing_to_stroke)
    centre = np.array(Apparatus().origin_in_tank_m)
    lab = np.einsum("tij,pj->tpi", R_wl, pts) + (traj.origin_lab_m + centre)[:, None, :]
    half = np.maximum(lab.max(axis=(0, 1)) - centre, centre - lab.min(axis=(0, 1)))  # the wing's reach about the centre
    names = ("length", "width", "height")

    def tank(factors):  # centred on the origin, each side `factor` times the wing's extent
        size = 2 * half * np.asarray(factors)
        return Apparatus(tank_length_m=size[0], tank_width_m=size[1], tank_height_m=size[2], origin_in_tank_m=tuple(size / 2))

    if vel == 0.0:
        check_envelope(traj, wing, Apparatus())  # the real tank: x and y skipped by the reach bound
    check_envelope(traj, wing, tank((1.01, 1.01, 1.01)))  # every axis placed point by point
    for j in range(3):
        tight = [1.01, 1.01, 1.01]
        tight[j] = 0.99
        with pytest.raises(InputError, match=f"leaves the tank along its {names[j]}"):
            check_envelope(traj, wing, tank(tight))


def test_the_outline_box_brackets_every_outline_point(wing):
    # check_envelope's first, sufficient test: bounds from the outline's bounding box must hold
    # every outline point's coordinate, for any in-plane direction (random rotations here),
    # and be reached by the box's corners (no looser than the box).
    from robowing.rig.apparatus import _box_extremes, _outline_box, _outline_wing

    rng = np.random.default_rng(3)
    a = rng.normal(size=(2, 3, 500))  # (x_w, y_w) lab components, 3 axes, 500 samples
    low, high = _box_extremes(a, _outline_box(wing))
    coords = np.einsum("pm,mkt->pkt", _outline_wing(wing), a)
    assert np.all(low <= coords.min(axis=0) + 1e-15) and np.all(high >= coords.max(axis=0) - 1e-15)
    x_min, x_max, y_min, y_max = _outline_box(wing)
    corners = np.array([[x_min, y_min], [x_min, y_max], [x_max, y_min], [x_max, y_max]])
    at_corners = np.einsum("pm,mkt->pkt", corners, a)
    assert np.allclose(low, at_corners.min(axis=0), rtol=0, atol=1e-15)
    assert np.allclose(high, at_corners.max(axis=0), rtol=0, atol=1e-15)


def test_the_paper_protocol_fits_the_apparatus(wing):
    for axis in ("roll", "pitch", "yaw"):
        for n, w in [(0.15, 8.0), (0.45, 8.0), (0.4, 14.0)]:
            check_envelope(build_trajectory(RunCondition(axis, n, w, sample_rate_hz=50).motion()), wing, Apparatus())


@pytest.mark.parametrize("axis,omega,vel", [("roll", 8.0, 0.0), ("pitch", -6.0, 0.0), ("yaw", 10.0, 0.0), ("y", 0.0, 0.01)])
def test_left_play_reusing_the_right_hydrodynamics_before_the_plane_moves_changes_nothing(axis, omega, vel, wing, oil, air):
    spec = RunCondition(axis, 0.35, omega, velocity_m_s=vel, n_trailing=0, sample_rate_hz=200).motion()
    right = play_fluids(spec, "right", [oil, air], wing)
    fresh = play_fluids(spec, "left", [oil, air], wing)
    reused = play_fluids(spec, "left", [oil, air], wing, reuse=right[0])
    # Equal to round-off: the wake's transport R_SL(t)ᵀ R_SL(t') is the identity only to rounding
    # when the still plane is tilted or turned, and chunk boundaries move.
    for a, b in zip(fresh, reused):
        for c in COMPONENTS:
            scale = np.abs(a.wrench_stroke["right"][c]).max()
            assert np.abs(a.wrench_stroke["right"][c] - b.wrench_stroke["right"][c]).max() <= 1e-13 * scale, c
        assert np.allclose(a.alpha_rad["right"], b.alpha_rad["right"], rtol=0, atol=1e-13)


def test_reuse_is_refused_for_a_different_flapping(wing, oil):
    a = play_fluids(RunCondition("roll", 0.35, 8.0, n_trailing=0, sample_rate_hz=200).motion(), "right", [oil], wing)[0]
    with pytest.raises(ValueError, match="static prefix"):
        play_fluids(RunCondition("roll", 0.30, 8.0, n_trailing=0, sample_rate_hz=200).motion(), "left", [oil], wing, reuse=a)
