"""The rig procedure through the sensor: tare, frames, mirror, low-pass, noise statistics, overload."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from robowing.experiments.condition import RunCondition
from robowing.experiments.procedure import measure, measure_runs, run_rig
from robowing.kinematics.config import InputError
from robowing.kinematics.frames import mirror_wrench
from robowing.sensor_model.params import load_sensor

FS = 200.0  # tests run at 200 Hz; the default is 1 kHz
NO_LOWPASS = math.inf


def _cond(axis="yaw", freq=0.4, omega=2.0, **kw):
    return RunCondition(axis=axis, freq_hz=freq, omega_deg_s=omega, sample_rate_hz=FS, **kw)


@pytest.fixture(scope="module")
def yaw_runs():
    return run_rig(_cond())


@pytest.fixture(scope="module")
def roll_runs():
    return run_rig(_cond("roll"))


def _fct(m):
    return m.stroke_mean(m.torque_pair_measured_stroke_Nm)


# -- the ideal chain -----------------------------------------------------------------------------


@pytest.mark.parametrize("runs_name", ["yaw_runs", "roll_runs"])
def test_ideal_sensor_measures_the_true_wrench_plus_what_the_tare_leaves(runs_name, request):
    """Noise, drift, quantisation and the anti-alias filter off, no low-pass: after the sensor-frame
    tare, the rotation with the recorded angles, the move to the S origin and the left wing's mirror,
    measured = true hydrodynamic pair load + buoyancy residual − air's own hydrodynamic load."""
    runs = request.getfixturevalue(runs_name)
    m = measure_runs(runs, noise=False, cutoff_hz=NO_LOWPASS)
    expected = m.wrench_pair_true_stroke + m.buoyancy_residual_stroke - m.air_tare_aero_stroke
    scale = np.abs(expected).max(axis=0)
    assert np.all(np.abs(m.wrench_pair_measured_stroke - expected) <= 1e-9 * scale)


def test_each_wing_played_on_the_right_apparatus_is_mirrored_back_onto_the_true_wing(roll_runs):
    """Hydrodynamic components only: each wing's measurement is the ideal two-wing rig's wing, less
    the air run's share of it (ρ_air/ρ_oil, the coefficients being Reynolds-independent)."""
    aero = ("translational", "rotational", "added_mass", "wake")
    runs = run_rig(roll_runs.condition, components=aero)
    m = measure_runs(runs, noise=False, cutoff_hz=NO_LOWPASS)
    share = 1.0 - runs.played["right"]["air"].fluid.density_kg_m3 / runs.true.fluid.density_kg_m3
    for side in ("right", "left"):
        true_side = sum(m.wrench_true_stroke[side][c] for c in aero)
        scale = np.abs(true_side).max(axis=0)
        assert np.all(np.abs(m.wrench_measured_stroke[side] - share * true_side) <= 1e-9 * scale)


@pytest.mark.parametrize("axis,omega", [("pitch", 6.0), ("none", 0.0)])
def test_a_motion_that_is_its_own_mirror_image_gives_the_left_wing_the_right_wings_play(axis, omega):
    """play_wings gives the left wing the right's results when the mirrored motion is the motion
    itself: the same numbers as the apparatus playing the mirrored left wing afresh, and each
    wing's measurement still draws its own noise."""
    from robowing.rig.apparatus import play_fluids

    cond = _cond(axis, 0.3, omega, n_trailing=0)
    runs = run_rig(cond)
    spec = cond.motion()
    assert spec.mirrored() == spec
    fresh = play_fluids(spec, "left", [runs.played["left"][f].fluid for f in runs.fluids], runs.played["left"][runs.fluids[0]].wing, runs.config)
    for f, r in zip(runs.fluids, fresh):
        shared = runs.played["left"][f]
        assert shared.mirrored and r.mirrored
        for c, w in r.wrench_stroke["right"].items():
            np.testing.assert_array_equal(shared.wrench_stroke["right"][c], w, err_msg=c)
    m = measure_runs(runs, noise=True, cutoff_hz=NO_LOWPASS, seed=3)
    assert not np.array_equal(m.wrench_measured_stroke["right"], mirror_wrench(m.wrench_measured_stroke["left"]))


def test_air_tare_removes_gravity_and_inertia_exactly(yaw_runs):
    runs = run_rig(yaw_runs.condition, components=("gravity", "inertia"))
    m = measure_runs(runs, noise=False, cutoff_hz=NO_LOWPASS)
    load = np.abs(runs.played["right"]["oil"].total("right")).max()
    assert load > 1e-2  # there was a load of order the wing's weight on the sensor ...
    assert np.abs(m.wrench_pair_measured_stroke).max() <= 1e-12 * load  # ... and the tare took it all


def test_air_tare_leaves_the_oil_buoyancy_and_it_is_reported(yaw_runs):
    """The residual is the oil's buoyancy minus its value at the auto-zero pose (minus the air's):
    of order ρ_oil V g ≈ 0.13 N on the 20 g PET-G wing, and exactly what is measured."""
    runs = run_rig(yaw_runs.condition, components=("gravity", "inertia", "buoyancy"))
    m = measure_runs(runs, noise=False, cutoff_hz=NO_LOWPASS)
    r = m.buoyancy_residual_stroke
    assert np.abs(m.wrench_pair_measured_stroke - r).max() <= 1e-9 * np.abs(r).max()
    wing = runs.true.wing
    buoyancy_N = 850.0 * wing.volume_m3 * 9.80665
    peak_force = np.linalg.norm(r[:, :3], axis=1).max()
    # Each wing leaves |B(t) − R B(0)| ≤ 2B; the pair at most 4B, and far more than nothing.
    assert 0.2 * buoyancy_N < peak_force <= 4.0 * buoyancy_N * (1 + 1e-9)
    summary = m.summary()
    assert summary["buoyancy_residual_force_mean_N"] == pytest.approx(list(m.stroke_mean(r)[:3]))


# -- low-pass --------------------------------------------------------------------------------------


def test_low_pass_keeps_the_stroke_averaged_fct(yaw_runs):
    raw = measure_runs(yaw_runs, noise=False, cutoff_hz=NO_LOWPASS)
    filtered = measure_runs(yaw_runs, noise=False)
    assert filtered.cutoff_hz == load_sensor().lowpass.cutoff_hz
    assert abs(_fct(filtered)[2] - _fct(raw)[2]) < 2e-3 * abs(_fct(raw)[2])


def test_edge_transient_stays_off_the_measured_stroke_without_a_trailing_stroke():
    """With no trailing stroke the record ends with the measured one; the periodic padding makes
    its filtered values match those of a run with a trailing stroke, where the edge is far."""
    short = measure(_cond(n_trailing=0), noise=False)
    long = measure(_cond(n_trailing=1), noise=False)
    n = short.t_s.size
    assert np.array_equal(short.measured, long.measured[:n])
    a = short.torque_pair_measured_stroke_Nm[short.measured]
    b = long.torque_pair_measured_stroke_Nm[:n][short.measured]
    assert np.abs(a - b).max() < 1e-2 * np.abs(b).max()


# -- noise ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def yaw_trials(yaw_runs):
    return np.array([_fct(measure_runs(yaw_runs, seed=k)) for k in range(256)])


def test_spread_of_the_stroke_averaged_fct_shrinks_as_one_over_root_k(yaw_trials):
    """Averages of K independent trials: std ∝ K^−1/2 (fitted over K = 1 … 32, 256 trials)."""
    x = yaw_trials[:, 2]
    Ks = np.array([1, 2, 4, 8, 16, 32])
    sd = np.array([x.reshape(-1, K).mean(axis=1).std(ddof=1) for K in Ks])
    slope = np.polyfit(np.log(Ks), np.log(sd), 1)[0]
    assert -0.62 < slope < -0.38
    assert np.all(np.abs(sd * np.sqrt(Ks) / sd[0] - 1.0) < 0.5)


def test_measured_fct_equals_the_true_fct_within_the_noise_band(yaw_runs, yaw_trials):
    """Mean over 256 trials = true + the tare's deterministic residual, within 4 standard errors;
    the residual itself is small against the FCT here (horizontal plane)."""
    ideal = measure_runs(yaw_runs, noise=False)
    true = ideal.stroke_mean(ideal.torque_pair_true_stroke_Nm)
    residual = ideal.stroke_mean(ideal.buoyancy_residual_stroke - ideal.air_tare_aero_stroke)[3:]
    se = yaw_trials.std(axis=0, ddof=1) / np.sqrt(len(yaw_trials))
    assert np.all(np.abs(yaw_trials.mean(axis=0) - (true + residual)) < 4 * se + 1e-3 * np.abs(true))
    assert abs(residual[2]) < 0.01 * abs(true[2])


def test_same_seed_gives_the_same_measurement_bit_for_bit(yaw_runs):
    a = measure_runs(yaw_runs, seed=11)
    b = measure_runs(yaw_runs, seed=11)
    c = measure_runs(yaw_runs, seed=12)
    for side in ("right", "left"):
        for fluid in ("oil", "air"):
            assert np.array_equal(a.gauge_V[side][fluid], b.gauge_V[side][fluid])
    assert np.array_equal(a.torque_pair_measured_stroke_Nm, b.torque_pair_measured_stroke_Nm)
    assert not np.array_equal(a.gauge_V["right"]["oil"], c.gauge_V["right"]["oil"])


# -- overload -------------------------------------------------------------------------------------


def test_overload_is_flagged_counted_and_reported_never_clipped(yaw_runs):
    base = load_sensor()
    small = base.with_(calibration=replace(base.calibration, rated_range=base.calibration.rated_range * 0.3))
    m = measure_runs(yaw_runs, noise=False, sensor=small, cutoff_hz=NO_LOWPASS)
    assert m.overload_count > 0
    assert m.overload["right"]["oil"][:, 3].any()  # the flapping moment about the sensor x axis
    s = m.summary()
    assert s["overload_count"] == m.overload_count and s["overload_by_run"]["right/oil"] > 0
    assert "Tx" in s["overload_by_axis"]["right/oil"]
    # flagged, not clipped: the ideal identity still holds through the overloaded samples
    expected = m.wrench_pair_true_stroke + m.buoyancy_residual_stroke - m.air_tare_aero_stroke
    assert np.abs(m.wrench_pair_measured_stroke - expected).max() <= 1e-9 * np.abs(expected).max()
    assert measure_runs(yaw_runs, noise=False).overload_count == 0  # the SI-25-0.25 range holds here


# -- the record and the inputs -------------------------------------------------------------------


def test_record_carries_the_documented_channels_and_a_json_summary(yaw_runs):
    m = measure_runs(yaw_runs, seed=3)
    rec = m.to_record("yaw-0.4Hz-2dps")
    T = m.t_s.size
    for name in (
        "run/measured",
        "pair/torque_stroke_measured_Nm",
        "pair/torque_stroke_true_Nm",
        "pair/force_stroke_measured_N",
        "pair/force_stroke_true_N",
        "pair/buoyancy_residual_wrench_stroke",
        "pair/air_tare_aero_wrench_stroke",
        "right/measured/wrench_stroke",
        "left/true/translational/wrench_stroke",
        "right/oil/gauge_V",
        "left/air/wrench_sensor",
        "right/oil/overload",
    ):
        assert rec.channels[name].shape[0] == T
    json.dumps(rec.summary)
    assert rec.summary["measurement"]["seed"] == 3 and rec.condition == m.condition.as_dict()


def test_measuring_in_air_is_refused():
    with pytest.raises(InputError, match="air tare"):
        run_rig(_cond(fluid="air"))


def test_cutoff_above_nyquist_is_refused(yaw_runs):
    with pytest.raises(InputError, match="cutoff_hz"):
        measure_runs(yaw_runs, cutoff_hz=150.0)


def test_a_rate_on_a_symmetric_run_is_refused_not_dropped():
    # axis "none" plays no plane motion: a rate given with it would be silently ignored.
    with pytest.raises(InputError, match="omega_deg_s = 2.0: must be 0 for axis 'none'"):
        RunCondition(axis="none", freq_hz=0.4, omega_deg_s=2.0)
    with pytest.raises(InputError, match="velocity_m_s = 0.1: must be 0 for axis 'none'"):
        RunCondition(axis="none", freq_hz=0.4, velocity_m_s=0.1)


@pytest.mark.parametrize(
    "d, expect",
    [
        ({"axis": "yaw"}, "run condition: missing key 'freq_hz'"),
        ({"axis": "yaw", "freq_hz": 0.4, "colour": "red"}, "run condition: unknown key 'colour'"),
        (["yaw", 0.4], "run condition: must be a table"),
    ],
)
def test_a_bad_logged_condition_is_one_line_naming_the_key(d, expect):
    with pytest.raises(InputError, match=expect) as info:
        RunCondition.from_dict(d)
    assert "\n" not in str(info.value)


def test_a_condition_round_trips_through_its_dict():
    c = _cond("roll", extras={"repeat": 1})
    assert RunCondition.from_dict(c.as_dict()) == c


@pytest.mark.parametrize("cutoff", ["ten", [10.0], float("nan"), -math.inf])
def test_a_cutoff_that_is_not_a_number_is_one_line(yaw_runs, cutoff):
    with pytest.raises(InputError, match="cutoff_hz = ") as info:
        measure_runs(yaw_runs, cutoff_hz=cutoff)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("trials", ["many", 2.5, 1, float("inf")])
def test_a_bad_trial_count_is_one_line(yaw_runs, trials):
    from robowing.experiments.procedure import noise_band

    with pytest.raises(InputError, match="trials = .*: must be a whole number >= 2"):
        noise_band(yaw_runs.condition, trials=trials, runs=yaw_runs)


def test_parameter_files_are_parsed_once_per_process_and_again_when_edited(tmp_path):
    """The procedure's per-process cache (a sweep's worker plays dozens of runs of the same
    files): the same object while the file is unchanged, the new contents once it is edited."""
    import os

    from robowing.experiments import procedure
    from robowing.kinematics.config import data_dir
    from robowing.rig.wing import load_wing

    path = tmp_path / "wing.toml"
    text = (data_dir() / "wings" / "cheng_deng_2010.toml").read_text()
    path.write_text(text)
    first = procedure._wing(str(path))
    assert procedure._wing(str(path)) is first and first == load_wing(path)
    path.write_text(text.replace('name = "cheng_deng_2010"', 'name = "edited"'))
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 10**9))  # a new mtime even on a coarse clock
    assert procedure._wing(str(path)).name == "edited"
    assert procedure._sensor("nano17_si25_025") is procedure._sensor("nano17_si25_025")
