"""The rig's measurement procedure: from a run condition to the measured pair wrench, as on the rig.

What a rig user does (Cheng & Deng 2010; docs/sensor.md gives every step with its numbers):

1. For each wing, one at a time on the single right-wing apparatus (``rig.apparatus.play``; the
   left wing is played as its mirror image), and for each fluid — the oil, then air:
   auto-zero the sensor at rest with the wing in its starting pose, play the kinematics, record
   the six gauge voltages and calibrate them (``sensor_model.transducer.record_run``).
2. Subtract the air run from the oil run, sample by sample, in the sensor frame: the same
   kinematics carry the same weight and inertia, so both cancel.
3. Rotate the tared wrench from the sensor frame to the stroke-plane frame with the recorded
   wing angles and move it to the stroke-plane origin (``sensor_model.mounting``); mirror the
   left wing's back (``kinematics.frames.mirror_wrench``).
4. Low-pass it with a zero-phase Butterworth (``scipy.signal.sosfiltfilt``), its cut-off a
   parameter. The record is padded at each end with its own neighbouring stroke (periodic
   padding, ``sensor_model.filters.periodic_pad``) for the filter's edge transient, so the
   transient falls on the padding; the symmetric strokes before and any trailing strokes after
   the measured ones put it further away still.
5. Add the two wings: the pair wrench about the stroke-plane origin, in S.

The tare cannot remove what differs between oil and air at the same kinematics: the oil's
buoyancy on the wing (minus the air's, minus both at the auto-zero pose) and the air's own
hydrodynamic load. Both are computed exactly, outside the noisy chain, and reported
(``buoyancy_residual_stroke``, ``air_tare_aero_stroke``). With every sensor error off and no
low-pass, ``measured = true + buoyancy_residual − air_tare_aero`` to rounding (tested).

The *true* wrench is the ideal two-wing rig in the measuring fluid (assembled from the apparatus
runs, which equal ``rig.model.simulate`` of both wings: ``ideal_pair``);
``true`` pair quantities are its hydrodynamic components (``rig.model.AERO_COMPONENTS``), the
load the experiment sets out to measure.

Randomness: one ``numpy.random.Generator`` per (wing, fluid) run, seeded from
``SeedSequence(seed, spawn_key=(i, j))`` (i: right 0, left 1; j: measuring fluid 0, tare 1), so a seed gives the same samples bit for bit.

Run ``python -m experiments.procedure`` for the noise band of the stroke-averaged FCT at the
paper's smallest signals (docs/sensor.md quotes its output).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from robowing.experiments.condition import RunCondition
from robowing.experiments.record import RunRecord
from robowing.kinematics.config import InputError, data_dir, require_range, resolve_data_path
from robowing.kinematics.frames import empty_columns, mirror_wrench
from robowing.kinematics.stroke_average import window_mean
from robowing.kinematics.trajectory import SIDES, Trajectory
from robowing.rig.apparatus import mirror_back, play_fluids
from robowing.rig.fluid import FLUID_NAMES, Fluid, load_fluid
from robowing.rig.model import AERO_COMPONENTS, ALL_COMPONENTS, COMPONENTS, HYDRO_COMPONENTS, RigConfig, RigResult, load_rig_config
from robowing.rig.wing import Wing, load_wing
from robowing.sensor_model.filters import zero_phase_lowpass
from robowing.sensor_model.mounting import sensor_pose_stroke, wrench_sensor_to_stroke, wrench_stroke_to_sensor
from robowing.sensor_model.params import AXIS_NAMES, DEFAULT_SENSOR, SensorParams, load_sensor
from robowing.sensor_model.transducer import Effects, record_run, sample_rate_of

__all__ = ["TARE_FLUID", "RigRuns", "Measurement", "run_rig", "play_wings", "ideal_pair", "measure_runs", "measure", "noise_band", "NoiseBand"]

#: The fluid the tare run is played in.
TARE_FLUID = "air"

#: Components present at rest (the load the auto-zero sees, in the starting pose).
_STATIC_COMPONENTS = ("gravity", "buoyancy")


#: Parameter objects loaded in this process: (loader, argument, device, inode, size, mtime) -> object.
_LOADED: dict[tuple, Any] = {}
_LOADED_MAX = 64


def _loaded(loader, arg, path_of):
    """``loader(arg)``, read once per process for each version of the file it reads.

    A sweep's worker plays dozens of runs of the same wing, fluids, rig configuration and
    sensor; parsing their TOML for each run costs more than some of the runs' steps. The key
    holds the identity of the file the loader's own lookup finds (``path_of(arg)``: its device
    and inode), its size and modification time, so an edited or replaced file is read again.
    An argument that does not resolve goes to the loader, which names the error."""
    try:
        st = os.stat(path_of(arg))
        key = (loader, arg, st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
        hash(key)
    except (InputError, OSError, TypeError):
        return loader(arg)
    if key not in _LOADED:
        if len(_LOADED) >= _LOADED_MAX:
            _LOADED.clear()
        _LOADED[key] = loader(arg)
    return _LOADED[key]


def _wing(name_or_path) -> Wing:
    return _loaded(load_wing, name_or_path, lambda a: resolve_data_path(a, "wings"))


def _fluid(name_or_path) -> Fluid:
    return _loaded(load_fluid, name_or_path, lambda a: resolve_data_path(FLUID_NAMES.get(str(a), a), "fluids"))


def _rig_config() -> RigConfig:
    return _loaded(load_rig_config, None, lambda _: data_dir() / "models" / "quasi_steady.toml")


def _sensor(name_or_path) -> SensorParams:
    return _loaded(load_sensor, name_or_path, lambda a: resolve_data_path(a, "sensors"))


@dataclass(frozen=True)
class RigRuns:
    """What the rig did for one condition, before any sensor.

    ``true``: the ideal two-wing rig in the measuring fluid. ``played[side][fluid]``: the
    apparatus run of that wing (``mirrored`` for the left) in that fluid; ``fluids`` is
    ``(measuring fluid, TARE_FLUID)``.
    """

    condition: RunCondition
    config: RigConfig
    true: RigResult
    played: dict
    fluids: tuple[str, str]

    @property
    def t_s(self) -> np.ndarray:
        return self.true.t_s


def run_rig(
    condition: RunCondition,
    components: tuple[str, ...] | None = None,
    config: RigConfig | None = None,
    *,
    wing: Wing | None = None,
    fluid: Fluid | None = None,
    aero: str | None = None,
) -> RigRuns:
    """Play ``condition`` on the rig: the ideal pair, and each wing in the oil and in air.

    ``components`` switches rig force components on (None: those of the rig configuration,
    ``data/models/quasi_steady.toml``). ``wing``, ``fluid``: parameter objects to play instead
    of loading ``condition.wing`` / ``condition.fluid`` from their files (a study's worker gets
    values, not paths); ``condition.fluid`` must then name ``fluid``.
    """
    if condition.fluid == TARE_FLUID:
        raise InputError(f"fluid = {condition.fluid!r}: the air tare would subtract the whole load; measure in oil")
    fluids = (condition.fluid, TARE_FLUID)
    cfg, played = play_wings(condition, fluids, components, config, wing=wing, fluid=fluid, aero=aero)
    return RigRuns(condition=condition, config=cfg, true=ideal_pair(played, condition.fluid), played=played, fluids=fluids)


def play_wings(
    condition: RunCondition,
    fluids: tuple[str, ...],
    components: tuple[str, ...] | None = None,
    config: RigConfig | None = None,
    *,
    wing: Wing | None = None,
    fluid: Fluid | None = None,
    aero: str | None = None,
) -> tuple[RigConfig, dict]:
    """Each wing of ``condition``, one at a time on the right-wing apparatus, in each of
    ``fluids`` (the envelope is checked by the apparatus). Returns the rig configuration used
    and ``played[side][fluid]`` (``RigRuns.played``). ``wing``, ``fluid``: as :func:`run_rig`."""
    cfg = config or _rig_config()
    # The aerodynamic model first (data/models/aero.toml: its coefficients, its induced flow),
    # then explicit components, which have the last word.
    cfg = cfg.with_aero(aero)
    if components is not None:
        cfg = cfg.with_components(components)
    spec = condition.motion()
    wing = wing if wing is not None else _wing(condition.wing)
    if condition.wing_shape:  # a CFD wing-shape file's outline on the wing's blade (rig.wing)
        from robowing.rig.wing import wing_with_outline
        from robowing.rig.wing_shape import read_wing_shape_ini

        wing = wing_with_outline(wing, read_wing_shape_ini(condition.wing_shape).outline())
    # A given fluid object stands for condition.fluid (a study's worker gets values, not paths).
    media = [fluid if (fluid is not None and name == condition.fluid) else _fluid(name) for name in fluids]
    right = play_fluids(spec, "right", media, wing, cfg)
    if spec.mirrored() == spec:
        # The motion is its own mirror image (a pitch run, a translation along x or z, still
        # strokes; no per-wing controls): the apparatus plays the left wing exactly as it played
        # the right, so its results are the right's (read-only, as every rig array).
        left = [replace(r, mirrored=True) for r in right]
    else:
        # The left wing's play shares the right's hydrodynamics until the plane moves (same to round-off).
        left = play_fluids(spec, "left", media, wing, cfg, reuse=right[0])
    return cfg, {"right": dict(zip(fluids, right)), "left": dict(zip(fluids, left))}


#: The names of :func:`kinematics_channels`, in its order.
KINEMATICS_CHANNELS = (
    "kinematics/phi_rad", "kinematics/phi_dot_rad_s", "kinematics/psi_rad", "kinematics/psi_dot_rad_s",
    "kinematics/R_stroke_to_lab", "kinematics/origin_lab_m", "kinematics/omega_plane_stroke_rad_s",
    "kinematics/velocity_plane_stroke_m_s",
)  # fmt: skip


def kinematics_channels(traj: Trajectory) -> dict[str, np.ndarray]:
    """The commanded motion as logged: wing angles and rates, and the stroke plane's pose.

    ``kinematics/phi_rad``, ``psi_rad`` and their rates (T,); ``kinematics/R_stroke_to_lab``
    (T,9) row-major; ``kinematics/origin_lab_m`` (T,3); ``kinematics/omega_plane_stroke_rad_s``
    and ``velocity_plane_stroke_m_s`` (T,3). The right wing's angles; the left wing's are the
    same (mirror-symmetric strokes).
    """
    arrays = (
        traj.phi_rad, traj.phi_dot_rad_s, traj.psi_rad, traj.psi_dot_rad_s, traj.R_stroke_to_lab.reshape(-1, 9),
        traj.origin_lab_m, traj.omega_plane_stroke_rad_s, traj.velocity_plane_stroke_m_s,
    )  # fmt: skip
    return dict(zip(KINEMATICS_CHANNELS, arrays, strict=True))


def record_channel_names(fluid: str, components: tuple[str, ...] | None = None, aero: str | None = None) -> list[str]:
    """The channels of :meth:`Measurement.to_record` for a run in ``fluid`` with the rig
    components ``components`` on (None: the rig configuration's with the aerodynamic model
    ``aero``, whose induced flow adds a component), in its order, without
    playing anything: the sweep checks a protocol against the log's channel limit with it
    (``tests/test_sweep.py`` checks it against a measured record)."""
    comps = _rig_config().with_aero(aero).components if components is None else tuple(components)
    names = [
        "run/measured", "pair/torque_stroke_measured_Nm", "pair/torque_stroke_true_Nm", "pair/force_stroke_measured_N",
        "pair/force_stroke_true_N", "pair/buoyancy_residual_wrench_stroke", "pair/air_tare_aero_wrench_stroke",
        *KINEMATICS_CHANNELS,
    ]  # fmt: skip
    for side in SIDES:
        names.append(f"{side}/measured/wrench_stroke")
        names += [f"{side}/true/{c}/wrench_stroke" for c in ALL_COMPONENTS if c in comps]
        for f in (fluid, TARE_FLUID):
            names += [f"{side}/{f}/gauge_V", f"{side}/{f}/wrench_sensor", f"{side}/{f}/overload"]
    return names


def ideal_pair(played: dict, fluid: str) -> RigResult:
    """The ideal two-wing rig in ``fluid``, assembled from the apparatus runs: the right wing as
    played, the left mirrored back. ``tests/test_rig_physics.py`` checks that this equals
    ``rig.model.simulate`` of both wings to 1e-10, so the rig need not be run a third time."""
    right, left = played["right"][fluid], played["left"][fluid]
    return RigResult(
        right.t_s,
        right.trajectory,
        {"right": dict(right.wrench_stroke["right"]), "left": mirror_back(left)},
        {"right": right.alpha_rad["right"], "left": -left.alpha_rad["right"]},
        right.config,
        right.fluid,
        right.wing,
        span_integration=right.span_integration,
    )


@dataclass(frozen=True)
class Measurement:
    """One condition measured through the sensor chain; SI, stroke-plane frame S about its origin.

    Attributes
    ----------
    condition : the run condition.
    t_s : (T,) time from the start from rest [s]; ``measured`` : (T,) bool, the measured strokes.
    wrench_true_stroke : side -> component -> (T,6), the ideal two-wing rig in the oil.
    wrench_measured_stroke : side -> (T,6), each wing after tare, rotation, shift, mirror and
        low-pass.
    gauge_V : side -> fluid -> (T,6) recorded gauge voltages [V].
    wrench_sensor : side -> fluid -> (T,6) calibrated wrench in the sensor frame about its
        reference point, relative to the auto-zero [N, N·m].
    overload : side -> fluid -> (T,6) bool, per sample and axis.
    buoyancy_residual_stroke : (T,6) the pair's buoyancy left by the air tare.
    air_tare_aero_stroke : (T,6) the pair's hydrodynamic load in air, which the tare subtracts.
    seed, noise, sensor, cutoff_hz : how it was measured (``cutoff_hz`` inf: no low-pass).
    kinematics : name -> (T,) or (T,k) commanded motion of the pair (``kinematics_channels``).
    """

    condition: RunCondition
    t_s: np.ndarray
    measured: np.ndarray
    wrench_true_stroke: dict
    wrench_measured_stroke: dict
    gauge_V: dict
    wrench_sensor: dict
    overload: dict
    buoyancy_residual_stroke: np.ndarray
    air_tare_aero_stroke: np.ndarray
    seed: int
    noise: bool
    sensor: str
    cutoff_hz: float
    kinematics: dict = field(default_factory=dict)
    components: tuple[str, ...] = field(default=COMPONENTS)
    span_integration: str = "strips"  # how the rig integrated the span (rig.model), "exact" | "strips"
    #: channel name -> how the log may store it compactly (``RunRecord.encodings``): the gauge
    #: voltages as ADC codes, the calibrated wrench recomputed from them.
    encodings: dict = field(default_factory=dict)

    # -- pair quantities -----------------------------------------------------------------
    @property
    def wrench_pair_true_stroke(self) -> np.ndarray:
        """(T,6) hydrodynamic load of both wings in the oil (no weight, buoyancy or inertia);
        summed once (read-only: the log and the summary read it four times)."""
        cached = self.__dict__.get("_pair_true")
        if cached is None:
            cached = empty_columns((self.t_s.size, 6))
            cached[...] = 0.0
            for side in SIDES:
                for name in HYDRO_COMPONENTS:
                    if name in self.wrench_true_stroke[side]:
                        cached += self.wrench_true_stroke[side][name]
            cached.flags.writeable = False
            object.__setattr__(self, "_pair_true", cached)  # not a field
        return cached

    @property
    def wrench_pair_measured_stroke(self) -> np.ndarray:
        return self.wrench_measured_stroke["right"] + self.wrench_measured_stroke["left"]

    @property
    def torque_pair_true_stroke_Nm(self) -> np.ndarray:
        """(T,3) roll, pitch, yaw torque of the pair [N·m]."""
        return self.wrench_pair_true_stroke[:, 3:]

    @property
    def torque_pair_measured_stroke_Nm(self) -> np.ndarray:
        return self.wrench_pair_measured_stroke[:, 3:]

    @property
    def force_pair_true_stroke_N(self) -> np.ndarray:
        return self.wrench_pair_true_stroke[:, :3]

    @property
    def force_pair_measured_stroke_N(self) -> np.ndarray:
        return self.wrench_pair_measured_stroke[:, :3]

    # -- overload ------------------------------------------------------------------------
    def overload_counts(self) -> dict[str, int]:
        """``"side/fluid"`` -> samples with any axis overloaded."""
        return {f"{s}/{f}": int(np.count_nonzero(m.any(axis=1))) for s, by_fluid in self.overload.items() for f, m in by_fluid.items()}

    @property
    def overload_count(self) -> int:
        """Overloaded samples over the four runs (a sample counts once whatever the axes)."""
        return sum(self.overload_counts().values())

    # -- averages and the log ------------------------------------------------------------
    def stroke_mean(self, array) -> np.ndarray:
        """Time mean over the measured strokes of a (T, …) array (trapezoid rule, window ends
        interpolated: ``kinematics.stroke_average.window_mean``)."""
        spec = self.condition.motion()
        return window_mean(self.t_s, array, spec.measured_start_s, spec.measured_end_s)

    def to_record(self, run_id: str) -> RunRecord:
        """The run as the log stores it (channel list: docs/sensor.md)."""
        ch: dict[str, np.ndarray] = {
            "run/measured": self.measured,
            "pair/torque_stroke_measured_Nm": self.torque_pair_measured_stroke_Nm,
            "pair/torque_stroke_true_Nm": self.torque_pair_true_stroke_Nm,
            "pair/force_stroke_measured_N": self.force_pair_measured_stroke_N,
            "pair/force_stroke_true_N": self.force_pair_true_stroke_N,
            "pair/buoyancy_residual_wrench_stroke": self.buoyancy_residual_stroke,
            "pair/air_tare_aero_wrench_stroke": self.air_tare_aero_stroke,
        }
        ch.update(self.kinematics)
        for side in SIDES:
            ch[f"{side}/measured/wrench_stroke"] = self.wrench_measured_stroke[side]
            for comp, w in self.wrench_true_stroke[side].items():
                ch[f"{side}/true/{comp}/wrench_stroke"] = w
            for fluid in self.gauge_V[side]:
                ch[f"{side}/{fluid}/gauge_V"] = self.gauge_V[side][fluid]
                ch[f"{side}/{fluid}/wrench_sensor"] = self.wrench_sensor[side][fluid]
                ch[f"{side}/{fluid}/overload"] = self.overload[side][fluid]
        return RunRecord(run_id=run_id, condition=self.condition.as_dict(), t_s=self.t_s, channels=ch, summary=self.summary(), encodings=dict(self.encodings))

    def summary(self) -> dict[str, Any]:
        """JSON-ready stroke means (SI) and the measurement's settings and overload report."""
        mean = lambda a: [float(x) for x in self.stroke_mean(a)]  # noqa: E731
        buoy = self.stroke_mean(self.buoyancy_residual_stroke)
        air = self.stroke_mean(self.air_tare_aero_stroke)
        return {
            "measurement": {
                "seed": int(self.seed),
                "noise": bool(self.noise),
                "sensor": self.sensor,
                "cutoff_hz": None if math.isinf(self.cutoff_hz) else float(self.cutoff_hz),
                "components": list(self.components),
                "tare_fluid": TARE_FLUID,
                "span_integration": self.span_integration,
            },
            "torque_stroke_measured_mean_Nm": mean(self.torque_pair_measured_stroke_Nm),
            "torque_stroke_true_mean_Nm": mean(self.torque_pair_true_stroke_Nm),
            "force_stroke_measured_mean_N": mean(self.force_pair_measured_stroke_N),
            "force_stroke_true_mean_N": mean(self.force_pair_true_stroke_N),
            "buoyancy_residual_torque_mean_Nm": [float(x) for x in buoy[3:]],
            "buoyancy_residual_force_mean_N": [float(x) for x in buoy[:3]],
            "air_tare_aero_torque_mean_Nm": [float(x) for x in air[3:]],
            "overload_count": self.overload_count,
            "overload_by_run": self.overload_counts(),
            "overload_by_axis": {
                f"{s}/{f}": {AXIS_NAMES[i]: int(n) for i, n in enumerate(m.sum(axis=0)) if n}
                for s, by_fluid in self.overload.items()
                for f, m in by_fluid.items()
                if m.any()
            },
        }


def _resolve_cutoff(cutoff_hz, params: SensorParams, fs: float) -> float:
    if cutoff_hz is None:
        return params.lowpass.cutoff_hz
    if isinstance(cutoff_hz, (int, float, np.number)) and not isinstance(cutoff_hz, bool) and math.isinf(cutoff_hz) and cutoff_hz > 0:
        return math.inf
    return require_range("cutoff_hz", cutoff_hz, 0.0, 0.5 * fs, low_open=True, high_open=True, unit="Hz")


def _rest_load(result: RigResult) -> np.ndarray:
    """(1,6) the load at rest in the starting pose, about the S origin in S (index 0 = t = 0)."""
    return result.total("right", _STATIC_COMPONENTS)[:1]


def measure_runs(
    runs: RigRuns,
    seed: int = 0,
    noise: bool = True,
    sensor: str | SensorParams = DEFAULT_SENSOR,
    cutoff_hz: float | None = None,
    effects: Effects | None = None,
) -> Measurement:
    """Measure rig runs through the sensor chain (see the module docstring).

    ``noise`` False turns every sensor error and the anti-alias filter off
    (``Effects.ideal()``); ``effects`` overrides it part by part. ``cutoff_hz``: the zero-phase
    low-pass cut-off [Hz] (None: the sensor file's ``[procedure]``; ``math.inf``: no low-pass).
    """
    params = sensor if isinstance(sensor, SensorParams) else _sensor(sensor)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"seed = {seed!r}: must be a whole number >= 0")
    eff = effects if effects is not None else (Effects.real() if noise else Effects.ideal())
    t = runs.t_s
    fs = sample_rate_of(t)
    cutoff = _resolve_cutoff(cutoff_hz, params, fs)
    period_samples = int(round(fs / runs.condition.freq_hz))
    point_wing = params.reference_point_wing_m

    gauge_V: dict = {}
    wrench_sensor: dict = {}
    overload: dict = {}
    measured: dict = {}
    buoyancy: dict = {}
    air_aero: dict = {}
    encodings: dict = {}
    for i, side in enumerate(SIDES):
        gauge_V[side], wrench_sensor[side], overload[side] = {}, {}, {}
        poses = {}
        buoy_sensor = {}
        for j, fluid in enumerate(runs.fluids):
            res = runs.played[side][fluid]
            same = [pose for f, pose in poses.items() if runs.played[side][f].trajectory is res.trajectory]
            # The oil run and its air tare play one trajectory (rig.model.simulate_fluids): one pose.
            R_ss, p = same[0] if same else sensor_pose_stroke(res.trajectory.wings["right"].R_wing_to_stroke, params.mounting.R_sensor_to_wing, point_wing)
            poses[fluid] = (R_ss, p)
            load = wrench_stroke_to_sensor(res.total("right"), R_ss, p)
            rest = wrench_stroke_to_sensor(_rest_load(res), R_ss[:1], p[:1])[0]
            rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(i, j)))
            rec = record_run(load, rest, res.t_s, params, rng, eff)
            gauge_V[side][fluid] = rec.gauge_V
            wrench_sensor[side][fluid] = rec.wrench_sensor
            # What the DAQ recorded is ADC codes and the calibration: the log stores those
            # (the writer checks that they give back the values, else stores the values).
            if eff.quantisation:
                encodings[f"{side}/{fluid}/gauge_V"] = {"quantum": float(params.daq.lsb_V)}
            encodings[f"{side}/{fluid}/wrench_sensor"] = {
                "calibrated_from": f"{side}/{fluid}/gauge_V", "bias": [float(x) for x in rec.bias_V],
                "matrix": [[float(x) for x in row] for row in np.asarray(params.user_matrix)],
            }  # fmt: skip
            overload[side][fluid] = rec.overload
            b = wrench_stroke_to_sensor(res.total("right", ("buoyancy",)), R_ss, p)
            buoy_sensor[fluid] = b - b[0]  # what the auto-zero leaves of it
        oil, air = runs.fluids
        R_ss, p = poses[oil]
        mirrored = runs.played[side][oil].mirrored

        def back(w):  # the left wing was played as its mirror image on the right-wing apparatus
            return mirror_wrench(w) if mirrored else w

        def to_stroke(w_sensor):
            return back(wrench_sensor_to_stroke(w_sensor, R_ss, p))

        tared = to_stroke(wrench_sensor[side][oil] - wrench_sensor[side][air])
        measured[side] = tared if math.isinf(cutoff) else zero_phase_lowpass(tared, cutoff, fs, params.lowpass.order, period_samples)
        buoyancy[side] = to_stroke(buoy_sensor[oil] - buoy_sensor[air])
        air_aero[side] = back(runs.played[side][air].total("right", HYDRO_COMPONENTS))

    # The pair wrenches are sums of logged channels: the log stores them as the few bits by which
    # they differ from the sums of the stored (float32) terms, and gives back the same values.
    for key, cols in (("torque_stroke_{}_Nm", [3, 4, 5]), ("force_stroke_{}_N", [0, 1, 2])):
        encodings[f"pair/{key.format('measured')}"] = {"sum_of": [[f"{side}/measured/wrench_stroke", cols] for side in SIDES]}
        terms = [[f"{side}/true/{c}/wrench_stroke", cols] for side in SIDES for c in HYDRO_COMPONENTS if c in runs.true.wrench_stroke[side]]
        if terms:
            encodings[f"pair/{key.format('true')}"] = {"sum_of": terms}
    return Measurement(
        condition=runs.condition,
        t_s=t,
        measured=runs.true.trajectory.measured,
        wrench_true_stroke={side: dict(runs.true.wrench_stroke[side]) for side in SIDES},
        wrench_measured_stroke=measured,
        gauge_V=gauge_V,
        wrench_sensor=wrench_sensor,
        overload=overload,
        buoyancy_residual_stroke=buoyancy["right"] + buoyancy["left"],
        air_tare_aero_stroke=air_aero["right"] + air_aero["left"],
        seed=int(seed),
        noise=bool(noise) if effects is None else eff != Effects.ideal(),
        sensor=params.name,
        cutoff_hz=cutoff,
        components=runs.config.components,
        span_integration=runs.true.span_integration,
        kinematics=kinematics_channels(runs.true.trajectory),
        encodings=encodings,
    )


def measure(
    condition: RunCondition,
    seed: int = 0,
    noise: bool = True,
    sensor: str | SensorParams = DEFAULT_SENSOR,
    components: tuple[str, ...] | None = None,
    cutoff_hz: float | None = None,
    aero: str | None = None,
) -> Measurement:
    """Play ``condition`` on the rig and measure it through the sensor (see the module docstring);
    ``aero``: an aerodynamic model of ``data/models/aero.toml`` (None: the rig configuration's)."""
    return measure_runs(run_rig(condition, components, aero=aero), seed=seed, noise=noise, sensor=sensor, cutoff_hz=cutoff_hz)


@dataclass(frozen=True)
class NoiseBand:
    """The spread of the stroke-averaged pair torque over ``trials`` fresh-noise measurements.

    ``mean_Nm``, ``std_Nm`` (3,): over the trials; ``true_Nm`` (3,): the true (hydrodynamic)
    stroke mean; ``residual_Nm`` (3,): buoyancy residual minus the air tare's hydrodynamics, the
    deterministic offset the tare leaves; ``ideal_Nm`` (3,): the noise-free measurement.
    """

    condition: RunCondition
    trials: int
    mean_Nm: np.ndarray
    std_Nm: np.ndarray
    true_Nm: np.ndarray
    residual_Nm: np.ndarray
    ideal_Nm: np.ndarray

    def fraction(self, axis: int) -> float:
        """Noise band (one standard deviation) as a fraction of the true stroke-averaged torque."""
        return float(self.std_Nm[axis] / abs(self.true_Nm[axis]))


def noise_band(
    condition: RunCondition,
    trials: int = 32,
    sensor: str | SensorParams = DEFAULT_SENSOR,
    runs: RigRuns | None = None,
    effects: Effects | None = None,
) -> NoiseBand:
    """Measure ``condition`` ``trials`` times with seeds 0 … trials−1 (one rig run, fresh sensor
    noise each time; ``effects`` as in :func:`measure_runs`, default all on)."""
    whole = isinstance(trials, (int, float, np.number)) and not isinstance(trials, bool) and math.isfinite(trials) and int(trials) == trials
    if not whole or trials < 2:
        raise InputError(f"trials = {trials!r}: must be a whole number >= 2")
    runs = runs or run_rig(condition)
    values = np.array([_fct(measure_runs(runs, seed=k, sensor=sensor, effects=effects)) for k in range(int(trials))])
    ideal = measure_runs(runs, noise=False, sensor=sensor)
    return NoiseBand(
        condition=condition,
        trials=int(trials),
        mean_Nm=values.mean(axis=0),
        std_Nm=values.std(axis=0, ddof=1),
        true_Nm=ideal.stroke_mean(ideal.torque_pair_true_stroke_Nm),
        residual_Nm=ideal.stroke_mean(ideal.buoyancy_residual_stroke - ideal.air_tare_aero_stroke)[3:],
        ideal_Nm=_fct(ideal),
    )


def _fct(m: Measurement) -> np.ndarray:
    return m.stroke_mean(m.torque_pair_measured_stroke_Nm)


def _main() -> None:  # pragma: no cover - a measurement script, quoted in docs/sensor.md
    axes = ("roll", "pitch", "yaw")
    white_only = Effects(noise=True, offset=True, drift=False, quantisation=True, anti_alias=True)
    print("stroke-averaged pair FCT through the default sensor chain, 32 trials per row, 1 kHz, 10 Hz zero-phase low-pass")
    head = ("axis", "n Hz", "w deg/s", "true N mm", "std N mm", "std/FCT", "no-drift", "ideal-true", "residual")
    print("{:6} {:>5} {:>7} {:>10} {:>9} {:>8} {:>9} {:>10} {:>9}".format(*head))
    for freq, omega in ((0.4, 2.0), (0.15, 8.0)):
        for k, axis in enumerate(axes):
            cond = RunCondition(axis=axis, freq_hz=freq, omega_deg_s=omega)
            runs = run_rig(cond)
            nb = noise_band(cond, runs=runs)
            nw = noise_band(cond, runs=runs, effects=white_only)
            print(
                f"{axis:6} {freq:5.2f} {omega:7.1f} {nb.true_Nm[k] * 1e3:10.4f} {nb.std_Nm[k] * 1e3:9.4f} "
                f"{nb.fraction(k):8.4f} {nw.fraction(k):9.4f} {(nb.ideal_Nm[k] - nb.true_Nm[k]) * 1e3:10.4f} {nb.residual_Nm[k] * 1e3:9.4f}"
            )


if __name__ == "__main__":  # pragma: no cover
    _main()
