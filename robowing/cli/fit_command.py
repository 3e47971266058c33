"""``robowing fit SWEEP.mcap [--json OUT] [--figures DIR [--figure-formats png,svg]] [--ablation OTHER.mcap ...]``.

:func:`robowing.api.fits.fit` (``robowing.fit`` in Python) reads a sweep through the log's reader, fits FCT against frequency and angular velocity per
axis and FCF against velocity (``analysis.fits``), sets the printed and derived models beside
every slope (``analysis.model_comparison``), refits with each force component switched off
(``analysis.ablation``), prints a table, and writes the JSON report (schema:
``docs/analysis.md``) and the figures (``analysis.figures``).
"""

from __future__ import annotations

import json
import os
import contextlib
from pathlib import Path

from robowing.cli.names import ROTATION_AXES, TRANSLATION_AXES
from robowing.experiments.output_files import check_output_dir, check_output_file, write_text_atomic
from robowing.kinematics.config import InputError


def add_parser(sub) -> None:
    p = sub.add_parser("fit", help="fit FCT/FCF slopes of a sweep file against the analytic models, with the component ablation")
    p.add_argument("sweep", metavar="SWEEP.mcap", help="sweep file written by robowing sweep")
    p.add_argument("--json", metavar="OUT", help="write the fit report (JSON) to this file")
    p.add_argument("--figures", metavar="DIR", help="write the figures (PNG; see --figure-formats) into this directory")
    p.add_argument(
        "--figure-formats", metavar="LIST", default="png",
        help="comma-separated formats of the --figures files: png, svg (default png; png,svg for both, as before 0.2)",
    )  # fmt: skip
    p.add_argument(
        "--ablation", metavar="OTHER.mcap", action="append", default=[],
        help="a sweep of the same conditions measured with force components switched off (repeatable)",
    )  # fmt: skip
    p.set_defaults(func=run)


def write_json(path: str | os.PathLike, report: dict) -> Path:
    """Write ``report`` atomically (``experiments.output_files``; ``/dev/stdout`` is written in place)."""
    text = json.dumps(report, indent=2, sort_keys=False, allow_nan=False) + "\n"
    return write_text_atomic(check_output_file(path, "--json", allow_stream=True), text, "--json")


def _num(x, fmt: str) -> str:
    """``x`` formatted, or a dash of the same width."""
    return format(x, fmt) if x is not None else "-".rjust(int("".join(c for c in fmt.split(".")[0] if c.isdigit()) or 1))


def format_report(report: dict) -> str:
    """The slopes, their ratios to the models, the pitch model choice and the ablation, as text."""
    s = report["sweep"]
    lines = [f"{s['file']}: protocol {s['protocol']} (seed {s['seed']}), {s['n_runs']} runs; measured through the sensor (true wrench in brackets)"]
    head = f"  {'axis':6}{'family':10}{'n':>3}  {'slope':>10} {'95 % CI':>22} {'R2':>7}  {'(true)':>10}  {'printed':>9} {'derived':>9}  {'/printed':>8} {'/derived':>8}  unit"
    lines.append(head)
    blocks = [(a, f, report["fits"][a][f]) for a in ROTATION_AXES for f in ("frequency", "omega")]
    blocks += [(a, "velocity", report["fcf"][a]) for a in TRANSLATION_AXES]
    for axis, family, b in blocks:
        ci = b.get("ci95")
        ci_text = f"[{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "-"
        true = (b.get("true") or {}).get("slope")
        lines.append(
            f"  {axis:6}{family:10}{b['n']:>3}  {_num(b['slope'], '10.4g')} {ci_text:>22} {_num(b['r2'], '7.4f')}  {_num(true, '10.4g')}  "
            f"{_num(b['predicted_slope_printed'], '9.4g')} {_num(b['predicted_slope_derived'], '9.4g')}  "
            f"{_num(b['ratio_printed'], '8.3f')} {_num(b['ratio_derived'], '8.3f')}  {b['unit']}"
        )
    q = report["fits"]["pitch"]["frequency"].get("quadratic")
    if q:
        p = q.get("p_value")
        lines.append(
            f"pitch against frequency, linear or quadratic (F-test at 5 %): {q['preferred'] or 'untestable (too few points)'}"
            + (f", p = {p:.3g}; quadratic R2 {_num(q['r2'], '.4f')}, x^2 share of the range {_num(q['curvature_share'], '.3f')}" if p is not None else "")
            + (f"; true wrench: {q['true']['preferred']}" if q.get("true") else "")
        )
    for axis in ROTATION_AXES:
        pf = report["fits"][axis].get("peak_fraction")
        if pf and pf.get("measured") is not None:
            lines.append(f"{axis}: FCT / single-wing peak torque at {pf['freq_hz']:g} Hz, {pf['omega_deg_s']:g} deg/s: {100 * pf['measured']:.1f} % (true {_num(pf['true'] and 100 * pf['true'], '.1f')} %)")
    for route, data in (report.get("ablation") or {}).items():
        if not data:
            continue
        lines.append(f"ablation ({route.replace('_', ' ')}): slope / full-rig slope")
        for name, per_axis in data.items():
            cells = [f"{a}/{f[:4]} {_num(b.get('ratio_to_full'), '.3f')}" for a, fams in per_axis.items() for f, b in fams.items()]
            lines.append(f"  {name:22} " + "  ".join(cells))
    return "\n".join(lines)


def run(args) -> int:
    # Imported here, not at the top: every command's module is imported to build the parser.
    from robowing.analysis.figure_list import FORMATS
    from robowing.api.fits import fit
    from robowing.experiments.progress import Stages

    # Refuse unwritable outputs before the fit, not after it.
    if args.json is not None:
        check_output_file(args.json, "--json", allow_stream=True)
    formats = tuple(f.strip().lower() for f in args.figure_formats.split(","))
    if any(f not in FORMATS for f in formats) or len(set(formats)) != len(formats):
        raise InputError(f"--figure-formats = {args.figure_formats!r}: must be png, svg or png,svg")
    if args.figures is not None:
        check_output_dir(args.figures, "--figures")
    with contextlib.ExitStack() as stack:
        if args.figures is not None:
            from robowing.analysis.figure_workers import FigureWorkers

            # Forked now: the workers import matplotlib and load its fonts while this process fits.
            workers = stack.enter_context(FigureWorkers())
        say = stack.enter_context(Stages("fit", not args.quiet))
        fitted = fit(args.sweep, ablation=args.ablation, progress=say)
        result, sweep = fitted.result, fitted.sweep
        say.close()  # the table below is printed: no stage line after it
        print(format_report(result.report))
        if args.json is not None:
            print(f"wrote {write_json(args.json, result.report)}")
        if args.figures is not None:
            say(f"drawing the figures into {args.figures}")
            files = workers.write(result, sweep, args.figures, formats)
            say.close()
            print(f"wrote {len(files)} figure files into {args.figures}")
    return 0
