"""Figures: every figure of a fitted sweep is written, in PNG (and SVG on request), non-empty and labelled."""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import stat

import matplotlib.colors
import matplotlib.text
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from robowing.analysis.figures import FORMATS, ablation_figure, fcf_figure, fit_figure, time_course_figure, write_figures
from robowing.analysis.fit_report import fit_file
from robowing.experiments.protocol import load_protocol
from robowing.experiments.sweep import SerialExecutor, run_sweep
from robowing.kinematics.config import InputError


@pytest.fixture(scope="module")
def ci_sweep_fit(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig")
    out = run_sweep(load_protocol("ci_reduced"), d / "ci.mcap", executor=SerialExecutor(), progress=False).path
    return fit_file(out)


def test_every_figure_is_written_in_png_and_svg(ci_sweep_fit, tmp_path):
    result, sweep = ci_sweep_fit
    files = write_figures(result, sweep, tmp_path / "figs", formats=FORMATS)
    assert len(files) == len(set(files)) == 8 * len(FORMATS)
    stems = {p.stem for p in files}
    expected = {f"fct_{kind}_{axis}" for kind in ("timecourse", "fit") for axis in ("roll", "pitch", "yaw")} | {"fcf_fit", "ablation"}
    assert stems == expected
    for stem in expected:
        for ext in FORMATS:
            p = tmp_path / "figs" / f"{stem}.{ext}"
            assert p.is_file() and p.stat().st_size > 5000, p
    assert (tmp_path / "figs" / "fct_fit_pitch.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "figs").glob(".*")), "temporary files left behind"


def test_png_by_default_and_the_same_files_from_one_process_or_several(ci_sweep_fit, tmp_path):
    result, sweep = ci_sweep_fit
    serial = write_figures(result, sweep, tmp_path / "one", workers=1)
    forked = write_figures(result, sweep, tmp_path / "two", workers=2)
    assert {p.suffix for p in serial} == {".png"} and [p.name for p in serial] == [p.name for p in forked]
    for a, b in zip(serial, forked):
        assert a.read_bytes() == b.read_bytes(), a.name
    with pytest.raises(InputError, match="figure formats"):
        write_figures(result, sweep, tmp_path / "bad", formats=("jpeg",))


def test_workers_forked_before_the_fit_draw_the_same_files_and_end_when_not_used(ci_sweep_fit, tmp_path):
    from robowing.analysis.figure_workers import FigureWorkers

    result, sweep = ci_sweep_fit
    serial = write_figures(result, sweep, tmp_path / "one", workers=1)
    with FigureWorkers(2) as early:  # as `robowing fit --figures` starts them, before the fit
        files = early.write(result, sweep, tmp_path / "early", ("png",))
    assert [p.name for p in files] == [p.name for p in serial]
    for a, b in zip(serial, files):
        assert a.read_bytes() == b.read_bytes(), a.name
    unused = FigureWorkers(2)  # the fit failed: nothing to draw, the process ends at once
    proc = unused._proc
    unused.close()
    assert proc is None or not proc.is_alive()


def test_a_drawing_error_reaches_the_caller_as_its_own_line(ci_sweep_fit, tmp_path, monkeypatch):
    from robowing.analysis import figure_workers
    from robowing.experiments.output_files import OutputError

    result, sweep = ci_sweep_fit

    def full_disk(*args, **kwargs):
        raise OutputError("--figures: no space left on the device")

    monkeypatch.setattr("robowing.analysis.figures.save_figure", full_disk)  # inherited by the fork
    with figure_workers.FigureWorkers(2) as w, pytest.raises(OutputError, match="no space left") as exc:
        w.write(result, sweep, tmp_path / "full", ("png",))
    assert "\n" not in str(exc.value)


def test_fit_figures_label_their_axes_with_units(ci_sweep_fit):
    result, _ = ci_sweep_fit
    fig = fit_figure(result, "yaw")
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes]
    assert labels[0] == ("flapping frequency n [Hz]", "stroke-averaged pair yaw torque [N·mm]")
    assert labels[1][0] == "stroke-plane turn per stroke ω/n [°/stroke]"
    legend = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert any(t.startswith("derived model") for t in legend) and any(t.startswith("printed model") for t in legend)


def test_a_figures_path_that_is_a_file_is_one_line(tmp_path):
    from robowing.kinematics.config import InputError

    f = tmp_path / "taken"
    f.write_text("")
    with pytest.raises(InputError, match="cannot create the directory") as exc:
        write_figures(None, None, f)
    assert "\n" not in str(exc.value)


# ---- figures as the paper draws them (issue 11) -------------------------------------------


def _drawn(fig):
    FigureCanvasAgg(fig).draw()  # secondary axes and legends get their final place at draw time
    return fig


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _assert_legends_outside_every_axes(fig):
    data_axes = [ax for ax in fig.axes if ax.get_lines() or ax.patches or ax.collections]
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)
    assert legends, "the figure has no legend to check"
    for leg in legends:
        box = leg.get_window_extent()
        for ax in data_axes:
            assert not _overlap(box, ax.get_window_extent()), f"a legend lies over the axes {ax.get_title()!r}"


def test_fct_against_frequency_carries_the_papers_reynolds_number_on_a_second_axis(ci_sweep_fit):
    result, _ = ci_sweep_fit
    fig = _drawn(fit_figure(result, "roll"))
    ax_n = fig.axes[0]
    (top,) = ax_n.child_axes
    assert top.get_xlabel().startswith("Reynolds number Re")
    # Re = U c̄_b / ν with U = 2Φ n R r̂2 and c̄_b = S/(R − r0), written out from the wing's fields
    w, fl = result.parameters.wing, result.parameters.fluid
    re_per_hz = 2 * math.radians(130.0) * w.length_m * w.r2_hat * (w.area_m2 / (w.length_m - w.root_offset_m)) / fl.kinematic_viscosity_m2_s
    (lo, hi), (re_lo, re_hi) = ax_n.get_xlim(), top.get_xlim()
    assert re_lo == pytest.approx(lo * re_per_hz, rel=1e-9) and re_hi == pytest.approx(hi * re_per_hz, rel=1e-9)
    # the paper quotes Re 700 at 0.35 Hz and 800 at 0.4 Hz in its oil
    assert 0.35 * re_per_hz == pytest.approx(700, rel=0.03) and 0.4 * re_per_hz == pytest.approx(800, rel=0.03)


def test_fct_against_angular_velocity_is_in_degrees_per_stroke_with_deg_s_on_top(ci_sweep_fit):
    result, _ = ci_sweep_fit
    fig = _drawn(fit_figure(result, "yaw"))
    ax_w = fig.axes[1]
    assert ax_w.get_xlabel() == "stroke-plane turn per stroke ω/n [°/stroke]"
    block = result.report["fits"]["yaw"]["omega"]
    n = block["at"]["freq_hz"]
    (measured,) = [line for line in ax_w.get_lines() if line.get_label() == "measured"]
    assert measured.get_xdata() == pytest.approx([p["x"] / n for p in block["points"]])  # ω/n, °/stroke
    assert measured.get_ydata() == pytest.approx([p["measured"] for p in block["points"]])
    (top,) = ax_w.child_axes
    assert top.get_xlabel().startswith("stroke-plane angular velocity ω [°/s]")
    assert top.get_xlim() == pytest.approx(tuple(n * x for x in ax_w.get_xlim()))
    # the fitted line is the report's fit, drawn against ω/n
    (fit,) = [line for line in ax_w.get_lines() if line.get_label().startswith("linear fit")]
    xs, ys = fit.get_xdata(), fit.get_ydata()
    assert ys == pytest.approx(block["intercept"] + block["slope"] * n * xs)
    assert f"{block['slope'] * n:.4g} N·mm/(°/stroke) ({block['slope']:.4g} N·mm/(°/s))" in fit.get_label()


def _texts(fig) -> list[str]:
    out = [t.get_text() for t in fig.findobj(matplotlib.text.Text)]
    return [t for t in out if t]


def test_every_figure_names_the_fluid_spells_units_one_way_and_keeps_legends_off_the_data(ci_sweep_fit):
    result, sweep = ci_sweep_fit
    figs = [time_course_figure(result, sweep, a) for a in ("roll", "pitch", "yaw")]
    figs += [fit_figure(result, a) for a in ("roll", "pitch", "yaw")] + [fcf_figure(result), ablation_figure(result)]
    for fig in figs:
        _drawn(fig)
        texts = _texts(fig)
        title = fig.get_suptitle() or fig.axes[0].get_title()
        assert title.endswith("mineral oil"), title
        assert not any("mineral_oil" in t or "N mm" in t for t in texts), [t for t in texts if "mineral_oil" in t or "N mm" in t]
        _assert_legends_outside_every_axes(fig)
    fit_texts = _texts(figs[3])
    assert any("N·mm/Hz" in t for t in fit_texts) and any("N·mm/(°/s)" in t for t in fit_texts)


def test_the_ablation_figure_leaves_out_families_the_sweep_does_not_have(ci_sweep_fit):
    result, _ = ci_sweep_fit
    labels = [t.get_text() for t in ablation_figure(result).axes[0].get_xticklabels()]
    assert "x\nvelocity" in labels and len(labels) == 9
    report = copy.deepcopy(result.report)
    for route in ("true_superposed", "sensor_rerun"):  # a sweep without translations
        for per_axis in (report["ablation"].get(route) or {}).values():
            for a in ("x", "y", "z"):
                per_axis.pop(a, None)
    fig = ablation_figure(dataclasses.replace(result, report=report))
    labels = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert labels == [f"{a}\n{f}" for a in ("roll", "pitch", "yaw") for f in ("frequency", "omega")]


def test_a_state_keeps_its_colour_across_the_mode_response_panels():
    from robowing.analysis.stability.analysis import species_report
    from robowing.analysis.stability.figures import mode_response_figure
    from robowing.rig.species import load_species

    species = load_species("drosophila")
    modes = species_report(species, "derived", with_sensitivity=False)["_modes"]
    fig = _drawn(mode_response_figure(modes, species.wingbeat_frequency_hz))
    colour = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            colour.setdefault(line.get_label(), set()).add(matplotlib.colors.to_hex(line.get_color()))
    assert len(colour) >= 6 and all(len(c) == 1 for c in colour.values()), colour
    assert len({next(iter(c)) for c in colour.values()}) == len(colour)  # and no two states share one
    _assert_legends_outside_every_axes(fig)


def test_figure_files_get_the_permissions_of_the_users_umask(tmp_path):
    from matplotlib.figure import Figure

    from robowing.analysis.figure_files import save_figure

    fig = Figure()
    fig.add_subplot().plot([0, 1])
    old = os.umask(0o027)
    try:
        paths = save_figure(fig, tmp_path, "probe")
    finally:
        os.umask(old)
    assert [stat.S_IMODE(p.stat().st_mode) for p in paths] == [0o640, 0o640]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["probe.png", "probe.svg"]


# -- issue 28: bands, the difference panel, overload flags, readable rates -----------------------


def test_the_confidence_band_is_the_textbook_one_and_contains_the_line():
    """ŷ ± t s √(1/N + (x − x̄)²/Sxx), checked against scipy's OLS covariance (a second route)."""
    import numpy as np
    from scipy import stats

    from robowing.analysis.figures import confidence_band

    rng = np.random.default_rng(4)
    x = np.linspace(0.1, 0.5, 9)
    y = -26 * x + 0.4 + rng.normal(scale=0.3, size=x.size)
    xq = np.linspace(0.0, 0.6, 13)
    lo, hi = confidence_band(x, y, xq)
    res = stats.linregress(x, y)
    X = np.stack([np.ones_like(x), x], 1)
    s2 = np.sum((y - X @ [res.intercept, res.slope]) ** 2) / (x.size - 2)
    cov = s2 * np.linalg.inv(X.T @ X)
    Xq = np.stack([np.ones_like(xq), xq], 1)
    half = stats.t.ppf(0.975, x.size - 2) * np.sqrt(np.einsum("ij,jk,ik->i", Xq, cov, Xq))
    yq = res.intercept + res.slope * xq
    np.testing.assert_allclose(lo, yq - half, rtol=1e-10)
    np.testing.assert_allclose(hi, yq + half, rtol=1e-10)
    assert np.argmin(hi - lo) == np.argmin(np.abs(xq - x.mean()))  # narrowest at the centroid
    assert confidence_band(x[:2], y[:2], xq) is None  # no degrees of freedom: no band
    assert confidence_band(x, y, xq, slope=res.slope * 1.1) is None  # not this line's band


def test_every_fit_draws_its_band_and_names_the_ci_in_the_legend(ci_sweep_fit):
    from matplotlib.collections import PolyCollection

    result, _ = ci_sweep_fit
    for fig in [fit_figure(result, a) for a in ("roll", "pitch", "yaw")] + [fcf_figure(result)]:
        for ax in fig.axes:
            if not ax.get_legend():
                continue
            legend = [t.get_text() for t in ax.get_legend().get_texts()]
            fits = [t for t in legend if t.startswith("linear fit")]
            if not fits:
                continue
            assert all("95 % CI [" in t or "no CI" in t for t in fits), fits
            if any("95 % CI [" in t for t in fits):
                assert any(isinstance(c, PolyCollection) for c in ax.collections), ax.get_title()
                assert "95 % confidence band of the fitted line" in legend


def test_the_difference_panel_averages_to_the_stroke_mean_fct(ci_sweep_fit):
    """Roll/yaw: right − (−left) = the pair, whose mean is the stroke-averaged FCT; pitch: the
    two half-strokes add, so the mean is twice it. The mean drawn must be those numbers."""
    import numpy as np

    from robowing.analysis.fit_report import time_course_run

    result, sweep = ci_sweep_fit
    for axis, factor in (("roll", 1.0), ("pitch", 2.0), ("yaw", 1.0)):
        fig = time_course_figure(result, sweep, axis)
        assert len(fig.axes) == 2
        top, diff = fig.axes
        assert diff.get_title().startswith("Difference panel")
        mean_line = next(t for t in diff.get_legend().get_texts() if t.get_text().startswith("mean, measured"))
        drawn = float(mean_line.get_text().split(":")[1].split("N")[0])
        tc = time_course_run(result.runs, axis, result.refs)
        stroke_mean = tc.torque_Nm["measured"][("roll", "pitch", "yaw").index(axis)] * 1e3
        assert drawn == pytest.approx(factor * stroke_mean, abs=0.02 + 0.02 * abs(stroke_mean)), axis
        measured = diff.get_lines()[0].get_ydata()
        span_top = np.ptp(top.get_lines()[0].get_ydata())
        assert np.ptp(measured) < span_top  # the panel's own scale


def test_study_figures_flag_overloaded_cells_and_fit_their_titles(tmp_path):
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq
    from matplotlib.patches import Rectangle

    from robowing.analysis.study_figures import collapse_figure, damping_map_figure, derived_fct_damping, read_study_table

    rows = []
    for phi in (100.0, 140.0):
        for aoa in (30.0, 45.0):
            rows.append({
                "cell_key": f"c{phi}-{aoa}", "stroke_amplitude_pp_deg": phi, "mid_stroke_aoa_deg": aoa, "freq_hz": 0.4,
                "stroke_amplitude_deg": phi / 2, "rotation_amplitude_deg": 90 - aoa, "fluid_density_kg_m3": 880.0,
                "wing_length_m": 0.21, "wing_mean_chord_m": 0.07, "wing_r1_hat": 0.5, "wing_r2_hat": 0.55, "wing_r3_hat": 0.6,
                "overload_samples": 80700 if phi == 140.0 and aoa == 30.0 else 0,
                **{f"fct_damping_{a}_true_Nm_per_rad_s": 0.05 * phi / 100 for a in ("roll", "pitch", "yaw")},
                **{f"fct_damping_{a}_measured_Nm_per_rad_s": 0.049 * phi / 100 for a in ("roll", "pitch", "yaw")},
                **{f"fct_damping_{a}_relative_error": -0.02 for a in ("roll", "pitch", "yaw")},
            })  # fmt: skip
    pq.write_table(pa.Table.from_pylist(rows), tmp_path / "t.parquet")
    cols = read_study_table(tmp_path / "t.parquet")
    model = derived_fct_damping(cols)
    fig = damping_map_figure(cols, "roll", model)
    FigureCanvasAgg(fig).draw()
    red = [p for ax in fig.axes for p in ax.patches if isinstance(p, Rectangle) and matplotlib.colors.to_hex(p.get_edgecolor()) == "#ff0000"]
    assert len(red) == 2  # the one overloaded cell, on both rows
    assert any("80700" in t for t in _texts(fig))
    # the title is inside the figure (not cut off)
    bbox = fig._suptitle.get_window_extent(fig.canvas.get_renderer())
    assert bbox.y1 <= fig.bbox.y1 + 0.5 and bbox.x0 >= -0.5 and bbox.x1 <= fig.bbox.x1 + 0.5
    col = collapse_figure(cols, model)
    FigureCanvasAgg(col).draw()
    ax = col.axes[0]
    measured = [c for c in ax.collections if "measured" in (c.get_label() or "") and "overload" not in c.get_label()]
    edges = np.concatenate([c.get_edgecolors() for c in measured])
    assert len({tuple(np.round(e, 3)) for e in edges}) > 1  # coloured by Φ, not one grey
    assert any(c.get_label() == "measured, sensor overload" for c in ax.collections)


def test_flight_rates_imaginary_axis_spans_the_points_not_pi(tmp_path, monkeypatch):
    import numpy as np

    from robowing.flight.figures import rate_figure

    z = [[-0.8, 0.15], [-0.8, -0.15], [0.3, 0.0], [-3.0, 0.0]]
    report = {
        "species": "test", "settings": {"freq_hz": 1.0}, "floquet": {"exponents": z}, "averaged": {"eigenvalues": z},
        "analytic": {"eigenvalues": z},
        "modes": [{"number": k + 1, "group": "longitudinal", "kind": "oscillation", "floquet_exponent": e, "averaged": e, "analytic": e, "simulated": e} for k, e in enumerate(z)],
    }  # fmt: skip
    import robowing.flight.figures as flight_figures

    captured = {}
    monkeypatch.setattr(flight_figures, "save_figure", lambda fig, d, stem: captured.setdefault("fig", fig) and [])
    rate_figure(report, tmp_path)
    fig = captured["fig"]
    lo, hi = fig.axes[0].get_ylim()
    assert 0.15 < hi < 0.5 and -0.5 < lo < -0.15
    assert not any(np.isclose(abs(line.get_ydata()[0]), np.pi) for line in fig.axes[0].get_lines() if len(line.get_ydata()))


def test_the_command_process_never_imports_matplotlib_the_drawing_process_does(ci_sweep_fit, tmp_path):
    """`robowing fit --figures` leaves matplotlib's import to the process forked before the fit,
    so that it happens beside the fit, not after it (analysis/figure_workers.py)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from robowing.analysis.figure_workers import FigureWorkers\n"
        "from robowing.api.fits import fit\n"
        "with FigureWorkers(2) as w:\n"
        f"    f = fit({str(ci_sweep_fit[1].path)!r})\n"
        f"    files = w.write(f.result, f.sweep, {str(tmp_path / 'figs')!r}, ('png',))\n"
        "print(len(files), 'matplotlib' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"})
    assert out.returncode == 0, out.stderr
    n, imported = out.stdout.split()
    assert int(n) == 8 and imported == "False"
