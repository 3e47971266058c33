"""Figures of a fitted sweep, as in Cheng & Deng's Figs 4–9, in PNG (and SVG on request).

- ``fct_timecourse_<axis>``: Figs 4 (roll), 6 (pitch), 8 (yaw) — the measured stroke of the
  run nearest 0.35 Hz at 8°/s: right wing, left wing, their total (all measured through the
  sensor, in the stroke-plane frame S, so the total is their sum), the pair with the plane
  static (the last symmetric stroke before the rotation, shifted by one period; its last 0.1
  stroke carries the rate ramp) and the prediction (that static torque plus the model's
  instantaneous FCT, ``analysis.fct_theory.fct_instantaneous``; the printed model has no pitch
  time course). Horizontal lines: the stroke means. Below, the difference panel: each wing
  (roll, yaw: right − left) or half-stroke (pitch: downstroke − upstroke) against its mirror
  image, which a still plane makes zero — the FCT is a few per cent of each wing's torque but
  all of that difference (``_difference_panel``).
- ``fct_fit_<axis>``: Figs 5, 7, 9 — stroke-averaged pair FCT against frequency (at 8°/s), with
  the Reynolds number on a second axis (the paper's definition,
  ``rig.reynolds.reynolds_blade_chord``, from the sweep's wing and fluid), and against the plane's
  turn per stroke ω/n in °/stroke (the paper's unit, at 0.4 Hz) with ω in °/s on a second axis:
  measured points, true points, the linear fit with its R², the printed and derived prediction
  lines; for frequency also the quadratic fit and the F-test verdict. Every fitted line has its
  95 % confidence band (shaded) and its slope's 95 % interval in the legend.
- ``fcf_fit``: the same for the FCF against the plane velocity (when the sweep has translations).
- ``ablation``: every slope with each component switched off, over the full rig's slope (only
  the families the sweep has).

Legends sit outside the axes, so they never cover data; titles name the fluid by its name
("mineral oil"); slopes are spelt in one way (:data:`SLOPE_UNIT`, e.g. N·mm/Hz).

Matplotlib's object API on the Agg canvas (no pyplot state, no display); files are written
atomically (a temporary file beside the target, then ``os.replace``). SVGs carry no date, so
the same sweep gives the same files.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from robowing.analysis.fct_theory import fct_instantaneous
from robowing.analysis.figure_files import save_figure
from robowing.analysis.figure_list import DEFAULT_FORMATS, FORMATS, check_formats
from robowing.analysis.fit_report import FitResult, time_course_run
from robowing.analysis.fits import ROTATION_AXES, TRANSLATION_AXES, family_runs
from robowing.analysis.model_comparison import family_kinematics, theory_inputs
from robowing.experiments.condition import RunCondition
from robowing.experiments.log import Sweep
from robowing.rig.reynolds import reynolds_blade_chord
from robowing.experiments.output_files import make_output_dir

__all__ = ["FORMATS", "DEFAULT_FORMATS", "SLOPE_UNIT", "write_figures", "time_course_figure", "fit_figure", "fcf_figure", "ablation_figure", "fluid_title", "confidence_band"]

_LABEL = {"frequency": "flapping frequency n [Hz]", "omega": "stroke-plane turn per stroke ω/n [°/stroke]", "velocity": "stroke-plane velocity v [m/s]"}
#: How a figure spells each family's slope (the report's ``unit`` values are the JSON's, kept).
SLOPE_UNIT = {"frequency": "N·mm/Hz", "omega": "N·mm/(°/s)", "omega_per_stroke": "N·mm/(°/stroke)", "velocity": "N/(m/s)"}
_AGAINST = {"frequency": "n", "omega": "ω/n", "velocity": "v"}
_FIG_NO = {"roll": (4, 5), "pitch": (6, 7), "yaw": (8, 9)}


def time_course_figure(result: FitResult, sweep: Sweep, axis: str) -> Figure | None:
    """Figs 4/6/8 for one rotation axis (None when the sweep has no run about it)."""
    tc = time_course_run(result.runs, axis, result.refs)
    if tc is None:
        return None
    rec = sweep.run(tc.run_id)
    i = ROTATION_AXES.index(axis)
    spec = RunCondition.from_dict(rec.condition).motion()
    t = np.asarray(rec.t_s, dtype=float)
    n, T = spec.freq_hz, spec.period_s
    t0, t1 = spec.measured_start_s, spec.measured_end_s
    inside = (t >= t0) & (t <= t1)
    ts = t[inside]
    phase = (ts - t0) / T
    ch = lambda name: np.asarray(rec.channels[name], dtype=float)  # noqa: E731
    right = ch("right/measured/wrench_stroke")[:, 3 + i] * 1e3
    left = ch("left/measured/wrench_stroke")[:, 3 + i] * 1e3
    total = ch("pair/torque_stroke_measured_Nm")[:, i] * 1e3
    true = ch("pair/torque_stroke_true_Nm")[:, i] * 1e3
    static = np.interp(ts - T, t, total)  # the previous (symmetric) stroke, one period earlier

    inp = theory_inputs(result.parameters, n, rec.condition)
    omega = np.zeros(3)
    omega[i] = math.radians(tc.omega_deg_s)
    fig = Figure(figsize=(9.5, 7.0), layout="constrained")
    ax, dx = fig.subplots(2, 1, height_ratios=(3, 2))
    # Wide under narrow: about pitch the two wings' torques coincide in S.
    ax.plot(phase, right[inside], color="tab:red", lw=2.4, alpha=0.55, label="right wing")
    ax.plot(phase, left[inside], color="tab:blue", lw=1.0, label="left wing")
    ax.plot(phase, total[inside], color="k", lw=1.8, label="total (pair)")
    ax.plot(phase, true[inside], color="0.5", lw=0.8, ls=":", label="total, true wrench")
    ax.plot(phase, static, color="tab:green", lw=1.0, ls="--", label="static stroke plane")
    predicted = None
    for variant, style in (("derived", "-."), ("printed", (0, (1, 1)))):
        change = fct_instantaneous(inp, n * ts, omega, variant)[:, i] * 1e3
        if np.all(np.isfinite(change)):
            if variant == "derived":
                predicted = static + change
            ax.plot(phase, static + change, color="tab:purple" if variant == "derived" else "tab:orange", lw=1.0, ls=style, label=f"prediction ({variant})")
    mean = tc.torque_Nm["measured"][i] * 1e3
    ax.axhline(mean, color="k", lw=0.8, ls="--", label=f"stroke mean, measured: {mean:.2f} N·mm")
    ax.axhline(0.0, color="0.8", lw=0.5)
    ax.set_xlabel("time in the measured stroke t/T [–]")
    ax.set_ylabel(f"{axis} torque about the stroke-plane axis [N·mm]")
    ax.set_title(f"{axis.capitalize()} FCT time course (cf. Fig. {_FIG_NO[axis][0]}): n = {n:g} Hz, ω = {tc.omega_deg_s:g}°/s, {fluid_title(result)}", fontsize=10)
    _legend_outside(ax, "right")
    _difference_panel(dx, axis, t, ts, t0, T, right, left, total, static, predicted)
    return fig


def _difference_panel(ax, axis: str, t, ts, t0: float, T: float, right, left, total, static, predicted) -> None:
    """The FCT on its own scale: each wing, or each half-stroke, against its mirror image.

    A still plane's load is mirror-symmetric (docs/frames.md): about roll and yaw the left
    wing's torque is the right's with its sign changed, and about pitch the downstroke's
    torque is the upstroke's with its sign changed (the drag reverses with the stroke). So
    right − (−left) = right + left, and downstroke − (−upstroke) at the same time into each
    half-stroke, vanish but for the rotation: their mean is the stroke-averaged FCT (twice it
    for the half-strokes, which add two samples of one stroke). Drawn: measured, the still
    plane (the previous stroke, ``static``) and the derived model's prediction
    (``predicted``, pair torque, or None), in N·mm."""
    if axis == "pitch":
        s = ts[ts <= t0 + 0.5 * T] - t0  # time into the half-stroke
        pair = lambda y: np.interp(s + 0.5 * T, ts - t0, y) + np.interp(s, ts - t0, y)  # noqa: E731
        diff, base = pair(np.interp(ts, t, total)), pair(static)
        pred = pair(predicted) if predicted is not None else None
        x, label = s / T, "time into the half-stroke t/T [–] (upstroke at t, downstroke at t + T/2)"
        what = "downstroke − (−upstroke)"
    else:
        inside = (t >= ts[0]) & (t <= ts[-1])
        diff, base, pred = (right + left)[inside], static, predicted
        x, label = (ts - t0) / T, "time in the measured stroke t/T [–]"
        what = "right wing − (−left wing)"
    ax.plot(x, diff, color="k", lw=1.5, label=f"measured: {what}")
    ax.plot(x, base, color="tab:green", lw=1.0, ls="--", label="static stroke plane")
    if pred is not None:
        ax.plot(x, pred, color="tab:purple", lw=1.0, ls="-.", label="prediction (derived)")
    mean = float(np.mean(diff))
    ax.axhline(mean, color="k", lw=0.8, ls=":", label=f"mean, measured: {mean:.2f} N·mm")
    ax.axhline(0.0, color="0.8", lw=0.5)
    ax.set_xlabel(label)
    ax.set_ylabel(f"{axis} torque [N·mm]")
    ax.set_title(f"Difference panel: {what} (mirror symmetry makes it zero for a still plane in steady flapping)", fontsize=9)
    _legend_outside(ax, "right")


def fluid_title(result: FitResult) -> str:
    """The sweep's fluid as a reader names it ("mineral oil"), not its file id ("oil")."""
    return result.parameters.fluid.name.replace("_", " ")


def _legend_outside(ax, where: str, ncol: int = 1) -> None:
    """The legend beside (``right``) or under (``below``) the axes, never over the data;
    the constrained layout makes room for it."""
    if where == "right":
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol, borderaxespad=0.0)


def _reynolds_per_hz(result: FitResult, axis: str) -> float | None:
    """Re / n of the frequency family's runs [1/Hz], the paper's definition (blade mean chord;
    Re is linear in n), from the sweep's wing and fluid and the runs' stroke amplitude."""
    runs = family_runs(result.runs, axis, "frequency", result.refs)
    if not runs:
        return None
    condition = family_kinematics(runs, axis, "frequency")["condition"]
    phi_pp_rad = 2.0 * math.radians(float(condition.get("stroke_amplitude_deg", 65.0)))  # peak to peak
    return reynolds_blade_chord(result.parameters.wing, result.parameters.fluid, 1.0, phi_pp_rad)


def _family_panel(ax, block: dict, family: str, axis: str, quantity: str, x_scale: float = 1.0) -> None:
    """One family's points, fits and predictions. ``x_scale`` divides the report's abscissa
    for the plot (the ω family is drawn in °/stroke: x_scale = n); slopes are given in the
    plotted unit and, where it differs, in the report's."""
    unit = SLOPE_UNIT[family]
    plot_unit = SLOPE_UNIT["omega_per_stroke"] if family == "omega" else unit
    slope_text = lambda s: f"{s * x_scale:.4g} {plot_unit}" + (f" ({s:.4g} {unit})" if plot_unit != unit else "")  # noqa: E731
    pts = block.get("points") or []
    ax.set_xlabel(_LABEL[family])
    ax.set_ylabel(f"stroke-averaged pair {quantity} [{'N·mm' if family != 'velocity' else 'N'}]")
    if not pts:
        ax.text(0.5, 0.5, "no runs in this sweep", ha="center", va="center", transform=ax.transAxes)
        return
    x = np.array([p["x"] for p in pts]) / x_scale
    ym = np.array([p["measured"] for p in pts])
    yt = np.array([p["true"] for p in pts])
    lo, hi = min(0.0, x.min()), x.max()
    pad = 0.05 * (hi - lo or 1.0)
    xx = np.linspace(lo - pad if lo < 0 else 0.0, hi + pad, 100)
    ax.plot(x, ym, "ko", ms=5, label="measured")
    ax.plot(x, yt, "o", mfc="none", mec="0.5", ms=7, label="true wrench")
    if block.get("slope") is not None:
        r2 = block.get("r2")
        r2_text = f", R² = {r2:.4f}" if r2 is not None else " (one point: through the origin)"
        ci = block.get("ci95")
        ci_text = f", 95 % CI [{ci[0] * x_scale:.4g}, {ci[1] * x_scale:.4g}] {plot_unit}" if ci else ", no CI (fewer than 3 points)"
        ax.plot(xx, block["intercept"] + block["slope"] * x_scale * xx, "k-", lw=1.2, label=f"linear fit: {slope_text(block['slope'])}{ci_text}{r2_text}")
        band = confidence_band(x, ym, xx, block["slope"] * x_scale)
        if band is not None:
            ax.fill_between(xx, band[0], band[1], color="0.6", alpha=0.3, lw=0, label="95 % confidence band of the fitted line")
    q = block.get("quadratic")
    if q is not None:
        c0, c1, c2 = q["coefficients"]
        xr = xx * x_scale
        ax.plot(xx, c0 + c1 * xr + c2 * xr**2, "k:", lw=1.0, label=f"quadratic, R² = {q['r2']:.4f}; F-test prefers {q['preferred']}" + (f" (p = {q['p_value']:.2g})" if q.get("p_value") is not None else ""))
    for variant, color in (("derived", "tab:purple"), ("printed", "tab:orange")):
        s = block.get(f"predicted_slope_{variant}")
        if s is not None:
            ax.plot(xx, s * x_scale * xx, color=color, ls="--", lw=1.0, label=f"{variant} model: {slope_text(s)}")
    ax.axhline(0.0, color="0.8", lw=0.5)
    at = ", ".join(f"ω = {v:g}°/s" if k == "omega_deg_s" else f"n = {v:g} Hz" for k, v in block.get("at", {}).items())
    ax.set_title(f"{axis}, against {_AGAINST[family]} (at {at})", fontsize=9)
    _legend_outside(ax, "below")


def confidence_band(x, y, xq, slope: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """(lower, upper) of the two-sided 95 % confidence band of the least-squares line through
    ``x``, ``y`` at ``xq``: ŷ ± t(0.975, N − 2) s √(1/N + (x − x̄)²/Sxx), with the fit's own t
    and slope error (``analysis.fits.linear_fit``). None when the fit has no interval (N < 3),
    or when ``slope`` is given and the refit does not reproduce it (the band belongs to
    another line)."""
    from robowing.analysis.fits import linear_fit

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    fit = linear_fit(x, y)
    if fit.ci95 is None or fit.slope_stderr is None:
        return None
    if slope is not None and not math.isclose(fit.slope, slope, rel_tol=1e-6, abs_tol=1e-12):
        return None
    t = (fit.ci95[1] - fit.slope) / fit.slope_stderr
    sxx = float(np.sum((x - x.mean()) ** 2))
    s = fit.slope_stderr * math.sqrt(sxx)
    half = t * s * np.sqrt(1.0 / x.size + (np.asarray(xq, dtype=float) - x.mean()) ** 2 / sxx)
    yq = fit(xq)
    return yq - half, yq + half


def fit_figure(result: FitResult, axis: str) -> Figure:
    """Figs 5/7/9 for one rotation axis: FCT against frequency and against ω."""
    fits = result.report["fits"][axis]
    fig = Figure(figsize=(11, 6.0), layout="constrained")
    ax_n, ax_w = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    _family_panel(ax_n, fits["frequency"], "frequency", axis, f"{axis} torque")
    re_per_hz = _reynolds_per_hz(result, axis)
    if re_per_hz is not None and fits["frequency"].get("points"):
        top = ax_n.secondary_xaxis("top", functions=(lambda n: n * re_per_hz, lambda re: re / re_per_hz))
        top.set_xlabel("Reynolds number Re = U c̄/ν, U = 2ΦnR r̂2, c̄ = S/(R − r0) (the paper's)", fontsize=8)
    n_w = float(fits["omega"].get("at", {}).get("freq_hz") or result.refs.freq_hz)
    _family_panel(ax_w, fits["omega"], "omega", axis, f"{axis} torque", x_scale=n_w)
    if fits["omega"].get("points"):
        top = ax_w.secondary_xaxis("top", functions=(lambda x: x * n_w, lambda w: w / n_w))
        top.set_xlabel(f"stroke-plane angular velocity ω [°/s] at n = {n_w:g} Hz", fontsize=8)
    fig.suptitle(f"{axis.capitalize()} flapping counter-torque (cf. Fig. {_FIG_NO[axis][1]}), {fluid_title(result)}", fontsize=10)
    return fig


def fcf_figure(result: FitResult) -> Figure | None:
    """FCF against the plane velocity along x, y, z (None without translation runs)."""
    fcf = result.report["fcf"]
    if not any(fcf[a].get("points") for a in TRANSLATION_AXES):
        return None
    fig = Figure(figsize=(15, 5.2), layout="constrained")
    for k, a in enumerate(TRANSLATION_AXES):
        _family_panel(fig.add_subplot(1, 3, k + 1), fcf[a], "velocity", a, f"force along {a}")
    fig.suptitle(f"Flapping counter-force (Eqns 6–8), {fluid_title(result)}", fontsize=10)
    return fig


def ablation_figure(result: FitResult) -> Figure | None:
    """Every FCT/FCF slope with each component off, as a ratio to the full rig (true wrench by
    superposition; sensor re-runs where the sweep has them)."""
    abl = result.report["ablation"]
    routes = [("true_superposed", abl.get("true_superposed") or {}), ("sensor_rerun", abl.get("sensor_rerun") or {})]
    keys = [(a, f) for a in ROTATION_AXES for f in ("frequency", "omega")] + [(a, "velocity") for a in TRANSLATION_AXES]
    variants = sorted({v for _, r in routes for v in r})
    ratio = lambda data, v, a, f: (((data.get(v) or {}).get(a) or {}).get(f) or {}).get("ratio_to_full")  # noqa: E731
    # Only the families some series has a value for: a sweep without translations gets no
    # empty velocity groups.
    keys = [(a, f) for a, f in keys if any(ratio(data, v, a, f) is not None for _, data in routes for v in variants)]
    series = []
    for route, data in routes:
        for v in variants:
            ratios = [ratio(data, v, a, f) for a, f in keys]
            if any(r is not None for r in ratios):
                series.append((route, v, [np.nan if r is None else r for r in ratios]))
    if not series:
        return None
    fig = Figure(figsize=(2.0 + 1.0 * len(keys), 5.2), layout="constrained")
    ax = fig.add_subplot()
    width = 0.8 / len(series)
    xs = np.arange(len(keys))
    for j, (route, v, ratios) in enumerate(series):
        offset = (j - (len(series) - 1) / 2) * width
        ax.bar(xs + offset, ratios, width, label=f"{v.replace('_', ' ')} ({route.replace('_', ' ')})", hatch=None if route == "true_superposed" else "//")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(xs, [f"{a}\n{f}" for a, f in keys], fontsize=8)
    ax.set_ylabel("slope / slope of the full rig [–]")
    ax.set_title(f"Component ablation: each slope refitted with a component switched off, {fluid_title(result)}", fontsize=10)
    _legend_outside(ax, "below", ncol=2)
    return fig


def draw_job(result: FitResult, sweep: Sweep | None, d: Path, job: tuple[str, str | None], formats) -> list[Path]:
    """Draw one figure of ``figure_list.plan_figures``' ``job`` into ``d``; returns its files (none when
    the sweep has nothing for it). ``sweep`` is read only by the time courses."""
    kind, axis = job
    with warnings.catch_warnings():
        # A sweep about one axis family leaves the other panels empty; matplotlib then warns that
        # it cannot lay them out, a line on stderr that is no news (the figure is drawn).
        warnings.filterwarnings("ignore", message="constrained_layout not applied", category=UserWarning)
        if kind == "timecourse":
            fig, stem = time_course_figure(result, sweep, axis), f"fct_timecourse_{axis}"
        elif kind == "fit":
            fig, stem = fit_figure(result, axis), f"fct_fit_{axis}"
        elif kind == "fcf":
            fig, stem = fcf_figure(result), "fcf_fit"
        else:
            fig, stem = ablation_figure(result), "ablation"
        return [] if fig is None else save_figure(fig, d, stem, formats=formats)


def write_figures(result: FitResult, sweep: Sweep, directory: str | os.PathLike, formats=DEFAULT_FORMATS, workers: int | None = None) -> list[Path]:
    """Every figure of a fitted sweep into ``directory`` (created), in each of ``formats`` (of
    :data:`FORMATS`; default PNG); returns the files written, in a fixed order.

    ``workers``: processes drawing the figures (default: the CPU count, at most 4; 1 draws in
    this process; ``analysis.figure_workers``). Matplotlib's drawing and layout are
    single-threaded Python, 0.3–0.8 s a figure, so forked workers (Linux; elsewhere one
    process) share the figures out; each figure's files depend on nothing but the fit, so they
    are the same whichever draws them. ``robowing fit`` starts the workers before the fit.
    """
    from robowing.analysis.figure_workers import FigureWorkers

    formats = check_formats(formats)
    make_output_dir(directory, "--figures")  # refused before a worker starts
    with FigureWorkers(workers) as pool:
        return pool.write(result, sweep, directory, formats)
