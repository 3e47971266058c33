"""Kinematics: the paper's strokes, analytic derivatives, frames and the stroke-plane motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robowing.kinematics.config import InputError
from robowing.kinematics.frames import MIRROR_Y, axis_angle_to_matrix, mirror_wrench, rotate_wrench, shift_wrench
from robowing.kinematics.motion_spec import MotionSpec
from robowing.kinematics.stroke_average import window_mean
from robowing.kinematics.trajectory import build_trajectory, trajectory_at
from robowing.kinematics.waveforms import Waveform, sinusoid

angles = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)


def test_paper_strokes_give_30_deg_at_midstroke_and_90_at_reversal():
    spec = MotionSpec(freq_hz=0.35)
    traj = trajectory_at(spec, np.array([0.0, 0.25, 0.5, 0.75]) / 0.35)
    assert np.allclose(np.degrees(traj.phi_rad), [65.0, 0.0, -65.0, 0.0], atol=1e-9)
    assert np.allclose(np.degrees(traj.alpha_geo_rad), [90.0, 30.0, 90.0, 30.0], atol=1e-9)


def test_run_starts_at_ventral_reversal_with_an_upstroke():
    traj = trajectory_at(MotionSpec(freq_hz=0.4), np.array([0.01]))
    assert traj.phi_rad[0] > 0 and traj.phi_dot_rad_s[0] < 0  # front, moving back


@pytest.mark.parametrize(
    "wave",
    [sinusoid(math.radians(65), "cos"), Waveform("square", math.radians(60), shape=3.0), Waveform("triangle", 1.0, shape=0.9)],
)
def test_waveform_derivatives_are_analytic(wave):
    t = np.linspace(0.0, 1.0, 2001)
    h = 1e-6
    f, d1, d2 = wave.evaluate(t)
    fp, d1p, _ = wave.evaluate(t + h)
    fm, d1m, _ = wave.evaluate(t - h)
    assert np.allclose(d1, (fp - fm) / (2 * h), rtol=1e-6, atol=1e-6 * np.abs(d1).max())
    assert np.allclose(d2, (d1p - d1m) / (2 * h), rtol=1e-5, atol=1e-5 * np.abs(d2).max())


def test_waveforms_are_periodic():
    for wave in (Waveform("square", 1.0, shape=5.0), Waveform("triangle", 1.0, shape=0.5)):
        t = np.linspace(0, 1, 50)
        for a, b in zip(wave.evaluate(t), wave.evaluate(t + 3.0)):
            assert np.allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(a).max())


def test_bad_waveform_shape_is_rejected():
    with pytest.raises(InputError, match="waveform.shape"):
        Waveform("triangle", 1.0, shape=1.5)


def test_wing_frames_are_right_handed_rotations():
    traj = build_trajectory(MotionSpec(freq_hz=0.3, omega_stroke_rad_s=(0.1, 0.0, 0.0), sample_rate_hz=100))
    for side in ("right", "left"):
        R = traj.wings[side].R_wing_to_stroke
        assert np.allclose(np.einsum("tji,tjk->tik", R, R), np.eye(3), atol=1e-12)
        assert np.allclose(np.linalg.det(R), 1.0)


def test_right_wing_frame_is_the_documented_rotation_sequence():
    from robowing.kinematics.frames import rot_y, rot_z

    traj = trajectory_at(MotionSpec(freq_hz=0.3), np.linspace(0.0, 3.0, 17))
    R0 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    expected = rot_z(-traj.phi_rad) @ rot_y(traj.psi_rad) @ R0
    assert np.allclose(traj.wings["right"].R_wing_to_stroke, expected, atol=1e-14)


def test_left_wing_is_the_mirror_image_of_the_right():
    traj = build_trajectory(MotionSpec(freq_hz=0.3, sample_rate_hz=100))
    r, l = traj.wings["right"], traj.wings["left"]
    assert np.allclose(l.R_wing_to_stroke, np.einsum("ij,tjk->tik", MIRROR_Y, r.R_wing_to_stroke) * [1, 1, -1], atol=1e-14)
    assert np.allclose(l.omega_wing_stroke_rad_s, -r.omega_wing_stroke_rad_s @ MIRROR_Y, atol=1e-14)


def test_wing_angular_velocity_matches_the_frame_derivative():
    spec = MotionSpec(freq_hz=0.4)
    t = np.linspace(0.1, 2.0, 40)
    h = 1e-6
    for side in ("right", "left"):
        R0 = trajectory_at(spec, t).wings[side]
        Rp = trajectory_at(spec, t + h).wings[side].R_wing_to_stroke
        Rm = trajectory_at(spec, t - h).wings[side].R_wing_to_stroke
        dR = (Rp - Rm) / (2 * h)
        W = dR @ np.swapaxes(R0.R_wing_to_stroke, 1, 2)  # [ω]×
        omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1)
        assert np.allclose(omega, R0.omega_wing_stroke_rad_s, atol=1e-6)


def test_plane_rotation_ramp_is_smooth_and_centred():
    spec = MotionSpec(freq_hz=0.35, omega_stroke_rad_s=(math.radians(8), 0, 0), n_trailing=1, sample_rate_hz=200)
    traj = build_trajectory(spec)
    rate = traj.omega_plane_stroke_rad_s[:, 0]
    assert np.all(rate[traj.t_s < spec.motion_start_s] == 0.0)
    assert np.allclose(rate[traj.measured], math.radians(8))
    up = traj.t_s <= spec.measured_end_s
    assert np.all(np.diff(rate[up]) >= -1e-15)
    # The plane stops at its final tilt for the trailing strokes.
    assert np.all(rate[traj.t_s >= spec.measured_end_s + spec.ramp_strokes * spec.period_s] == 0.0)
    # Horizontal (identity) at the middle of the measured stroke.
    mid = trajectory_at(spec, np.array([spec.measured_mid_s]))
    assert np.allclose(mid.R_stroke_to_lab[0], np.eye(3), atol=1e-12)


def test_stroke_window_mean_is_exact_for_a_sinusoid():
    t = np.arange(0, 10.0, 1e-3)
    n = 0.35
    y = np.sin(2 * np.pi * n * t) ** 2
    assert window_mean(t, y, 1 / n, 2 / n) == pytest.approx(0.5, abs=1e-6)


@settings(max_examples=50, deadline=None)
@given(angles, angles, angles, st.lists(st.floats(-10, 10), min_size=6, max_size=6))
def test_wrench_transforms_round_trip(a, b, c, w):
    R = axis_angle_to_matrix(np.array([a, b, c]))
    w = np.array(w)
    back = rotate_wrench(R.T, rotate_wrench(R, w))
    assert np.allclose(back, w, atol=1e-12)
    assert np.allclose(mirror_wrench(mirror_wrench(w)), w)
    r = np.array([a, b, c]) * 0.1
    assert np.allclose(shift_wrench(shift_wrench(w, r), -r), w, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(angles, angles, angles)
def test_rotation_vectors_give_proper_rotations(a, b, c):
    R = axis_angle_to_matrix(np.array([a, b, c]))
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_bad_motion_input_is_one_line_error():
    with pytest.raises(InputError, match=r"freq_hz = -1.*allowed range"):
        MotionSpec(freq_hz=-1)
    with pytest.raises(InputError, match="freq_hz"):
        MotionSpec(freq_hz=float("nan"))


def test_wing_frames_are_built_per_side_on_first_use_and_match_the_direct_build():
    import pickle

    from robowing.kinematics.trajectory import wing_angles, wing_frames
    from robowing.kinematics.wing_control import WingControl

    for left_control in (WingControl(), WingControl(stroke_amplitude_rad=0.1, alpha_mid_rad=-0.05)):
        spec = MotionSpec(freq_hz=0.3, omega_stroke_rad_s=(0.1, 0.0, 0.0), sample_rate_hz=100, control_left=left_control)
        traj = build_trajectory(spec)
        assert "built=[]" in repr(traj.wings)
        right = traj.wings["right"]
        assert "built=['right']" in repr(traj.wings) and traj.wings["right"] is right
        assert list(traj.wings) == ["right", "left"] and len(traj.wings) == 2
        for side in ("right", "left"):
            direct = wing_frames(side, *wing_angles(spec, side, traj.t_s))
            np.testing.assert_array_equal(traj.wings[side].R_wing_to_stroke, direct.R_wing_to_stroke)
            np.testing.assert_array_equal(traj.wings[side].omega_dot_wing_stroke_rad_s2, direct.omega_dot_wing_stroke_rad_s2)
        again = pickle.loads(pickle.dumps(traj))  # a study's workers send trajectories in results
        np.testing.assert_array_equal(again.wings["left"].R_wing_to_stroke, traj.wings["left"].R_wing_to_stroke)
    with pytest.raises(KeyError):
        traj.wings["middle"]


TRAJECTORY_FIELDS = (
    "t_s", "phi_rad", "phi_dot_rad_s", "phi_ddot_rad_s2", "psi_rad", "psi_dot_rad_s", "psi_ddot_rad_s2", "R_stroke_to_lab",
    "origin_lab_m", "omega_plane_stroke_rad_s", "omega_dot_plane_stroke_rad_s2", "velocity_plane_stroke_m_s",
    "accel_plane_stroke_m_s2", "measured",
)  # fmt: skip


@pytest.mark.parametrize(
    "omega, velocity, controls",
    [
        ((0.14, 0.0, 0.0), (0.0, 0.0, 0.0), "none"),  # roll
        ((0.0, 0.14, 0.0), (0.0, 0.0, 0.0), "none"),  # pitch: its own mirror image
        ((0.0, 0.0, -0.2), (0.0, 0.0, 0.0), "none"),  # yaw
        ((0.1, -0.07, 0.12), (0.0, 0.0, 0.0), "same"),  # non-principal, equal controls on both wings
        ((0.0, 0.0, 0.0), (0.0, 0.03, 0.01), "none"),  # translation
        ((0.08, 0.0, 0.05), (0.02, 0.03, 0.0), "none"),  # translation along turning axes (integrated origin)
        ((0.1, 0.0, 0.0), (0.0, 0.0, 0.0), "differ"),  # per-wing controls: built afresh
    ],
)
def test_mirrored_trajectory_is_the_trajectory_of_the_mirrored_spec(omega, velocity, controls):
    from robowing.kinematics.trajectory import mirrored_trajectory
    from robowing.kinematics.wing_control import WingControl

    offset = WingControl(stroke_amplitude_rad=0.1, alpha_mid_rad=-0.05)
    right = offset if controls != "none" else WingControl()
    left = offset if controls == "same" else WingControl()
    spec = MotionSpec(freq_hz=0.3, omega_stroke_rad_s=omega, velocity_stroke_m_s=velocity, sample_rate_hz=200, control_right=right, control_left=left)
    traj = build_trajectory(spec)
    traj.wings["right"]  # built before: the mirror shares it
    before = {f: getattr(traj, f).copy() for f in TRAJECTORY_FIELDS}
    got = mirrored_trajectory(traj)
    want = trajectory_at(spec.mirrored(), traj.t_s)  # built from the mirrored spec, independently
    assert got.spec == spec.mirrored()
    for f in TRAJECTORY_FIELDS:
        np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f)
        np.testing.assert_array_equal(getattr(traj, f), before[f], err_msg=f"{f} of the original changed")
    for side in ("right", "left"):
        for f in ("R_wing_to_stroke", "omega_wing_stroke_rad_s", "omega_dot_wing_stroke_rad_s2"):
            np.testing.assert_array_equal(getattr(got.wings[side], f), getattr(want.wings[side], f), err_msg=f"{side} {f}")
    assert (got.quarter_strokes is None) == (want.quarter_strokes is None) == (np.any(omega) and np.any(velocity))
    if want.quarter_strokes is not None:
        assert got.quarter_strokes.quarter_stroke_first == want.quarter_strokes.quarter_stroke_first
        for f in TRAJECTORY_FIELDS:
            np.testing.assert_array_equal(getattr(got.quarter_strokes, f), getattr(want.quarter_strokes, f), err_msg=f"quarter strokes {f}")
    # The mirror rules themselves, on the plane's pose: R → M R M.
    np.testing.assert_array_equal(got.R_stroke_to_lab, MIRROR_Y @ traj.R_stroke_to_lab @ MIRROR_Y)
    assert (got.wings["right"] is traj.wings["right"]) == (controls != "differ")


@pytest.mark.parametrize("stroke_phase_rad", [math.pi / 2, 1.2, -0.4])
def test_quarter_stroke_grid_holds_the_reversals_and_mid_half_strokes(stroke_phase_rad):
    """The grid computed with a run's samples: the motion at its points as computed on its own,
    around the whole run, and at the stroke's reversals (φ̇ = 0) and mid-half-strokes (φ = 0)
    alternately, whatever the stroke's phase."""
    from dataclasses import replace

    base = MotionSpec(freq_hz=0.3, omega_stroke_rad_s=(0.1, 0.0, 0.05), sample_rate_hz=100)
    spec = replace(base, stroke=replace(base.stroke, phase_rad=stroke_phase_rad))
    traj = build_trajectory(spec)
    grid = traj.quarter_strokes
    alone = trajectory_at(spec, grid.t_s, quarter_strokes=False)
    assert alone.quarter_strokes is None and grid.quarter_strokes is None
    for f in TRAJECTORY_FIELDS:  # the same elementwise operations on a longer array
        np.testing.assert_allclose(getattr(grid, f), getattr(alone, f), rtol=1e-14, atol=1e-14, err_msg=f)
    np.testing.assert_allclose(grid.wings["left"].R_wing_to_stroke, alone.wings["left"].R_wing_to_stroke, rtol=1e-14, atol=1e-14)
    n = spec.freq_hz
    assert grid.t_s[0] <= traj.t_s[0] - 0.75 / n and grid.t_s[-1] >= traj.t_s[-1]
    np.testing.assert_allclose(np.diff(grid.t_s), 0.25 / n, rtol=1e-12)
    k = grid.quarter_stroke_first + np.arange(grid.t_s.size)
    # Reversals at phase + 2π n t = π/2 + jπ, i.e. 4 n t = 2j + 1 − c: odd k.
    reversal = k % 2 == 1
    peak = spec.stroke.amplitude_rad * 2 * math.pi * n
    np.testing.assert_allclose(grid.phi_dot_rad_s[reversal], 0.0, atol=1e-9 * peak)
    np.testing.assert_allclose(grid.phi_rad[~reversal], 0.0, atol=1e-9)


def test_mirror_wrench_is_the_sign_per_component_bit_for_bit():
    w = np.random.default_rng(3).normal(size=(7, 6))
    # (M f, det(M) M τ) with the mirror matrix itself.
    np.testing.assert_array_equal(mirror_wrench(w), np.concatenate([w[:, :3] @ MIRROR_Y.T, -(w[:, 3:] @ MIRROR_Y.T)], axis=1))
    np.testing.assert_array_equal(mirror_wrench(w[0]), mirror_wrench(w)[0])


def test_the_plane_rate_ramp_is_its_polynomial_everywhere_and_integrates_and_differentiates_right():
    # smoothstep_ramp evaluates the polynomial only near the ramp: bit for bit the dense
    # formulas at every time (the ramp's ends and their neighbouring floats included), and,
    # checked numerically, ds = d(value)/dt and integral = ∫ value dt from t0.
    from scipy.integrate import cumulative_trapezoid

    from robowing.kinematics.trajectory import _smoothstep_ramp_at, smoothstep_ramp

    t0, d = 4.75, 0.25
    t = np.concatenate([np.linspace(0.0, 8.0, 80001), [t0, t0 + d, np.nextafter(t0, 0.0), np.nextafter(t0 + d, 9.0)]])
    s, ds, integral = smoothstep_ramp(t, t0, d)
    for got, dense in zip((s, ds, integral), _smoothstep_ramp_at(t, (t - t0) / d, t0, d)):
        assert np.array_equal(got, dense)
    grid = t[:80001]
    assert np.allclose(np.gradient(s[:80001], grid), ds[:80001], rtol=0, atol=1e-3 * ds.max())
    assert np.allclose(cumulative_trapezoid(s[:80001], grid, initial=0.0), integral[:80001], rtol=0, atol=1e-7)
    assert s[0] == 0.0 and s[80000] == 1.0 and integral[80000] == pytest.approx(8.0 - t0 - d / 2, abs=1e-12)
