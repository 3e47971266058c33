"""``robowing.fly``: free flight of a hovering insect, its periodic hover and Floquet stability.

The same operation as ``robowing flight``: trims the periodic hover of a species on the
free-flight model, computes the Floquet exponents of the orbit beside the averaged and the
analytic eigenvalues, flies ``wingbeats`` from the trim plus a perturbation and measures each
mode's rate from the flight (docs/flight.md); ``control="lqr"`` also flies the hover held by an
LQR acting once per wingbeat through the wing kinematics (docs/control.md).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from robowing.api._progress import Progress, stages

__all__ = ["FlightResult", "fly", "LIFT_CONTROLS"]

#: ``lift_control`` -> the kinematic parameter trimmed (with the mean stroke angle) for weight support.
LIFT_CONTROLS = {"amplitude": "stroke_amplitude_rad", "alpha": "alpha_mid_rad"}


@dataclass(frozen=True)
class FlightResult:
    """A flight.

    Attributes
    ----------
    report : the JSON object ``robowing flight --json`` prints (trim, Floquet, eigenvalues,
        measured rates; ``closed_loop`` and ``controller`` with ``control="lqr"``), without
        ``outputs``.
    study : the :class:`~robowing.flight.study.FlightStudy` (species, trim, Floquet, the
        averaged Jacobians, the open-loop run).
    run : the flight the outputs record (:class:`~robowing.flight.simulate.FlightRun`; the
        closed loop's with ``control="lqr"``): ``t_s`` (T,) [s], ``state`` (T,13) over
        ``flight.model.STATE13`` (position in the Earth frame, attitude quaternion, body
        velocity and rates, SI) and ``state8`` (T,8) over ``STATE8``.
    controls : the closed loop's kinematic-offset traces, or None.
    """

    report: dict
    study: Any
    run: Any
    controls: dict | None = None

    @property
    def t_s(self) -> np.ndarray:
        """(T,) time of the flight [s]."""
        return np.asarray(self.run.t_s)

    @property
    def euler_rad(self) -> np.ndarray:
        """(T,3) roll, pitch, yaw of the body [rad] (from the attitude quaternion)."""
        from robowing.kinematics.frames import quat_to_euler

        return quat_to_euler(np.asarray(self.run.state)[:, 3:7])

    @property
    def floquet_exponents(self) -> np.ndarray:
        """(8,) complex Floquet exponents of the periodic hover [1/s], over ``STATE8``."""
        return np.array([complex(re, im) for re, im in self.report["floquet"]["exponents"]])

    @property
    def stable(self) -> bool:
        """The periodic hover is stable (every Floquet multiplier inside the unit circle,
        the neutral ones aside)."""
        return bool(self.report["floquet"]["stable"])

    def write_mcap(self, path: str | os.PathLike, force: bool = False) -> Path:
        """The flight's MCAP log (``robowing flight --out``)."""
        from robowing.flight.log import write_flight_mcap

        if Path(path).exists() and not force:
            from robowing.kinematics.config import InputError

            raise InputError(f"path = {str(path)!r}: exists (not overwritten; remove it or pass force=True)")
        return write_flight_mcap(path, self.run, self.euler_rad, self.report, force=force, controls=self.controls, model=self.study.model)

    def write_recording(self, path: str | os.PathLike) -> Path:
        """The rerun recording (.rrd) of the body and its flapping wings (``robowing flight --save``)."""
        from robowing.flight.view import write_flight_recording

        return write_flight_recording(path, self.study, self.report, run=self.run, controls=self.controls)

    def write_figures(self, directory: str | os.PathLike) -> list[Path]:
        """The rate comparison figure (PNG and SVG) into ``directory`` (``robowing flight --figures``),
        and the region of attraction's where the flight swept it (``reach=True``)."""
        from robowing.flight.figures import rate_figure

        files = [Path(p) for p in rate_figure(self.report, directory)]
        if "reach" in self.report:
            from robowing.flight.figures import reach_figure

            files += [Path(p) for p in reach_figure(self.report["reach"], directory)]
        return files


def _perturbation(perturb) -> np.ndarray | None:
    from robowing.flight.model import STATE8
    from robowing.flight.simulate import parse_perturbation
    from robowing.kinematics.config import InputError

    if perturb is None:
        return None
    if isinstance(perturb, str):
        return parse_perturbation(perturb)
    if isinstance(perturb, Mapping):
        return parse_perturbation(",".join(f"{k}={float(v)!r}" for k, v in perturb.items()))
    dx = np.asarray(perturb, dtype=float)
    if dx.shape != (8,) or not np.all(np.isfinite(dx)):
        raise InputError(f"perturb: must be 'STATE=VALUE,...', a mapping or 8 finite numbers over {', '.join(STATE8)} (SI)")
    return dx


def check_flight_options(*, wingbeats, steps, control="none", latency_wingbeats=1, reach=False, ensemble=None, perturb_spread=None, spell=lambda name: name) -> None:
    """The flight's counts and the options that need another, refused with one line naming
    each as ``spell`` gives it (``robowing flight``: ``--wingbeats``; Python: ``wingbeats``).
    The command calls it before its cost estimate, :func:`fly` before the flight."""
    from robowing.kinematics.config import InputError

    for name, value, low, high in (("wingbeats", wingbeats, 1, 100000), ("steps", steps, 8, 4096), ("latency_wingbeats", latency_wingbeats, 0, 8), ("ensemble", ensemble, 1, 100000)):
        if name == "ensemble" and value is None:
            continue
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or not low <= value <= high:
            raise InputError(f"{spell(name)} = {value!r}: allowed range is [{low}, {high}], a whole number")
    if reach and control != "lqr":
        raise InputError(f"{spell('reach')}: needs {spell('control')} lqr (the region of attraction of the closed loop)")
    if perturb_spread is not None and ensemble is None:
        raise InputError(f"{spell('perturb_spread')}: needs {spell('ensemble')} N")


def fly(
    species: str | os.PathLike = "drosophila",
    *,
    wingbeats: int = 30,
    perturb: str | Mapping[str, float] | Sequence[float] | None = None,
    steps: int = 32,
    lift_control: str = "amplitude",
    control: str = "none",
    wake: str = "off",
    virtual: bool = True,
    kinematics: str | None = None,
    wing_shape: str | None = None,
    design: str = "map",
    latency_wingbeats: int = 1,
    reach: bool = False,
    ensemble: int | None = None,
    perturb_spread: str | None = None,
    seed: int = 0,
    aero: str | None = None,
    progress: Progress = False,
) -> FlightResult:
    """Trim, analyse and fly a hovering insect, as ``robowing flight`` does.

    Parameters
    ----------
    species : a species file in ``data/species`` (``"drosophila"``, ``"bumblebee"``, ...) or a path.
    wingbeats : wingbeats of free flight from the perturbed trim, in [1, 100000].
    perturb : the initial perturbation: ``"u=0.01,theta_deg=1"``, a mapping of the same, or 8
        numbers over u v w [m/s], p q r [rad/s], phi theta [rad]; None: 1e-6 of every state's scale.
    steps : RK4 steps per wingbeat, aligned to the reversals, in [8, 4096].
    lift_control : ``"amplitude"`` or ``"alpha"``: trimmed with the mean stroke angle for weight support.
    control : ``"none"`` or ``"lqr"``: also fly the closed loop.
    wake : ``"off"`` or ``"frozen"`` (the rig's wake evaluated on the orbit and held fixed).
    virtual : also measure the derivative matrix on the virtual rig, for comparison.
    kinematics : the species' kinematics set flown: ``"sinusoid"``, ``"measured"`` or a
        FLUSI/WABBIT kinematics file (default: the species file's; docs/kinematics_files.md).
    wing_shape : a FLUSI/WABBIT wing-shape file whose outline replaces the species' planform.
    design : with ``control="lqr"``: the plant the LQR is designed on, ``"map"`` (the
        stroboscopic map's Jacobians at the trim) or ``"averaged"``; both are reported.
    latency_wingbeats : with ``control="lqr"``: wingbeats between a measurement and the wings
        playing the command made from it, designed for and flown, in [0, 8].
    reach : with ``control="lqr"``: the region-of-attraction sweep, one batched ensemble.
    ensemble : fly this many flights at once (batched), each from ``perturb`` plus a draw of
        ``perturb_spread`` (``"STATE=SD,..."``, ``perturb``'s grammar) with ``seed``.
    aero : an aerodynamic model of ``data/models/aero.toml``, or ``"species"`` for the species
        file's own (default ``dickinson1999``; docs/aerodynamics.md). Another model than
        ``dickinson1999`` skips the virtual rig, which plays the rig's configuration.
    progress : stage lines on stderr (True), a callable taking each line, or False.
    """
    from robowing.kinematics.config import require_choice

    check_flight_options(wingbeats=wingbeats, steps=steps, control=control, latency_wingbeats=latency_wingbeats, reach=reach, ensemble=ensemble, perturb_spread=perturb_spread)
    require_choice("lift_control", lift_control, tuple(LIFT_CONTROLS))
    require_choice("control", control, ("none", "lqr"))
    require_choice("design", design, ("map", "averaged"))
    dx = _perturbation(perturb)
    spread = None
    if perturb_spread is not None:
        from robowing.flight.ensemble import parse_spread

        spread = parse_spread(perturb_spread)
    from robowing.rig.species import load_species

    sp = load_species(species).with_kinematics(kinematics).with_wing_shape(wing_shape)
    if aero is not None:
        from robowing.rig.model import aero_model_names

        require_choice("aero", aero, aero_model_names() + ("species",))
        if aero == "species":
            aero = sp.aero_model
    with stages("flight", progress) as say:
        return _fly(sp, int(wingbeats), dx, int(steps), lift_control, control, wake, virtual and aero in (None, "dickinson1999"), design, int(latency_wingbeats), reach, ensemble, spread, seed, aero, say)


def _fly(species, wingbeats, dx, steps, lift_control, control, wake, virtual, design_plant, latency, reach, ensemble, spread, seed, aero, say) -> FlightResult:
    from robowing.flight.report import build_report
    from robowing.flight.study import run_flight_study

    virtual_fn = None
    if virtual:
        from robowing.analysis.stability.virtual import virtual_derivatives
        from robowing.experiments.perturbation import run_perturbations

        def virtual_fn(sp, components):
            say("derivatives of the trimmed hover on the virtual rig")
            return virtual_derivatives(sp, run_perturbations, components=components, non_principal=False)

    say(f"trimming the periodic hover of {species.name} and its Floquet exponents")
    study = run_flight_study(
        species, n_wingbeats=wingbeats, perturbation=dx, steps_per_wingbeat=steps,
        free_controls=(LIFT_CONTROLS[lift_control], "mean_stroke_rad"), virtual=virtual_fn, wake=wake, aero=aero,
    )  # fmt: skip
    rep = build_report(study)
    rep["aero"] = aero or "dickinson1999"
    run, traces = study.run, None
    cl = limits = None
    if control == "lqr":
        from robowing.experiments.perturbation import run_control_perturbations, run_perturbations
        from robowing.flight.closed_loop import control_traces, map_jacobians, run_closed_loop_study, trim_offsets
        from robowing.flight.control_report import closed_loop_report
        from robowing.flight.lqr import ActuatorLimits, design_at_kinematics, wingbeat_design
        from robowing.flight.model import STATE8

        say("designing the LQR: the virtual rig's A and B, and the wingbeat map's Jacobians")
        m = study.model
        averaged, cd, _ = design_at_kinematics(
            m.species, trim_offsets(m.species, m.controls), m.components, run_perturbations, run_control_perturbations, n_strips=m.n_strips
        )
        Jx, Ju = map_jacobians(study.trim, averaged.inputs)
        d8 = averaged.in_order(STATE8)
        plants = {"map": (Jx, Ju), "averaged": (d8["Ad"], d8["Bd"])}
        designs = {k: wingbeat_design(k, A, B, averaged.inputs, m.reference_speed_m_s, m.freq_hz, latency) for k, (A, B) in plants.items()}
        latency_free = {k: wingbeat_design(k, A, B, averaged.inputs, m.reference_speed_m_s, m.freq_hz, 0) for k, (A, B) in plants.items()} if latency else None
        limits = ActuatorLimits()
        say(f"flying the closed loop, {wingbeats} wingbeats")
        cl = run_closed_loop_study(study, designs[design_plant], cd, n_wingbeats=wingbeats, jacobians=(Jx, Ju), designs=designs, latency_free=latency_free, averaged=averaged, limits=limits)
        rep.update(closed_loop_report(cl, study.run))
        run, traces = cl.run, control_traces(cl)  # the outputs record the closed-loop flight
        if reach:
            from robowing.flight.reach import reach_report, run_reach

            say("sweeping the region of attraction")
            rep["reach"] = reach_report(run_reach(study.trim, designs[design_plant], limits))
    if ensemble is not None:
        from robowing.flight.ensemble import ensemble_report, fly_ensemble, spread_perturbations

        loop = None
        if cl is not None:
            from robowing.flight.closed_loop import CommandLoop

            loop = CommandLoop(cl.design, study.trim.state8, limits)
        say(f"flying an ensemble of {ensemble} flights")
        P = spread_perturbations(study.run.perturbation, np.zeros(8) if spread is None else spread, ensemble, seed)
        rep["ensemble"] = ensemble_report(fly_ensemble(study.trim, P, wingbeats, loop), study.model.state_scales(), spread, seed)
    rep["flight"] = {"outcome": study.run.outcome}
    return FlightResult(report=rep, study=study, run=run, controls=traces)
