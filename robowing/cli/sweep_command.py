"""``robowing sweep``: run a protocol's runs in parallel into one MCAP file and print its results.

With no arguments it runs the paper's protocol (``data/protocols/cheng_deng_2010.toml``) and
writes ``cheng_deng_2010-seed0.mcap`` in the current directory. The table it prints is read
back from that file through the log's reader: per run, the stroke-averaged pair torque about
the rotation axis (FCT, N·mm) or the pair force along the translation axis (FCF, mN), as
measured through the sensor chain and as the rig's true hydrodynamic load. The sweep is
:func:`robowing.api.sweeps.sweep` (``robowing.sweep`` in Python).
"""

from __future__ import annotations

import sys

from robowing.experiments.output_files import check_output_file
from robowing.cli.names import DEFAULT_PROTOCOL
from robowing.experiments.termination import Terminated, sigterm_as_interrupt

_AXIS_INDEX = {"roll": 0, "pitch": 1, "yaw": 2, "x": 0, "y": 1, "z": 2}


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="run a protocol (default: the paper's) into an MCAP file and print the stroke-averaged results")
    p.add_argument("--protocol", default=DEFAULT_PROTOCOL, metavar="FILE", help="protocol file, or a name in data/protocols (default: %(default)s)")
    p.add_argument("--out", metavar="PATH", help="output MCAP file (default: <protocol>-seed<seed>.mcap here)")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: the CPU count)")
    p.add_argument("--seed", type=int, metavar="N", help="root seed of the runs' noise (default: the protocol's)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted sweep: run only the runs that are missing")
    p.add_argument("--force", action="store_true", help="replace an existing output file and discard old parts (not with --resume)")
    p.add_argument("--aero", default=None, metavar="NAME", help="aerodynamic model of data/models/aero.toml for every run (default: the protocol's [rig] aero, else dickinson1999)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--viewer-rate", default="auto", metavar="auto|full|HZ",
                   help="samples of the viewer copies (/<run>/plot/...): auto (100 a stroke and every sample a plot's line needs to stay within 0.5%% of the channel's range), full (every sample) or a rate in Hz; the array channels keep every sample (default: %(default)s)")
    p.add_argument("--kinematics", default=None, metavar="FILE.ini", help="every run plays this FLUSI/WABBIT kinematics file (also the protocol's [rig] kinematics; docs/kinematics_files.md)")
    p.add_argument("--wing-shape", default=None, metavar="FILE.ini", help="every run's wing takes this FLUSI/WABBIT wing-shape outline (also [rig] wing_shape)")
    p.set_defaults(func=run)


def summary_rows(sweep) -> list[tuple[str, str, str, str, str, str, str]]:
    """(run, axis, n [Hz], rate, measured, true, unit) per run: the stroke mean along its axis."""
    rows = []
    for rec in sweep.runs:
        c, s = rec.condition, rec.summary
        axis = c["axis"]
        if axis in ("roll", "pitch", "yaw"):
            key, scale, unit = "torque_stroke_{}_mean_Nm", 1e3, "N·mm"
            rate = f"{c['omega_deg_s']:g} deg/s"
        elif axis in ("x", "y", "z"):
            key, scale, unit = "force_stroke_{}_mean_N", 1e3, "mN"
            J = c.get("extras", {}).get("advance_ratio")
            rate = f"J {J:g}" if J is not None else f"{c['velocity_m_s']:g} m/s"
        else:
            rows.append((rec.run_id, axis, f"{c['freq_hz']:g}", "-", "-", "-", ""))
            continue
        k = _AXIS_INDEX[axis]

        def value(which):
            v = s.get(key.format(which))
            return f"{v[k] * scale:.3f}" if isinstance(v, list) and len(v) == 3 else "-"

        rows.append((rec.run_id, axis, f"{c['freq_hz']:g}", rate, value("measured"), value("true"), unit))
    return rows


def format_table(rows) -> str:
    head = ("run", "axis", "n [Hz]", "rate", "measured", "true", "unit")
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    right = {2, 4, 5}

    def line(r):
        return "  ".join(str(x).rjust(w) if i in right else str(x).ljust(w) for i, (x, w) in enumerate(zip(r, widths))).rstrip()

    return "\n".join([line(head), line(tuple("-" * w for w in widths)), *map(line, rows)])


def run(args) -> int:
    # Imported here, not at the top: every command's module is imported to build the parser.
    from robowing.api.sweeps import sweep as run_sweep
    from robowing.experiments.log import read_sweep
    from robowing.experiments.sweep import SweepFailed, default_output, kept_runs, parts_dir
    from robowing.cli import one_line

    if args.resume and args.force:  # refused before the protocol is even read, as by the study
        from robowing.kinematics.config import InputError

        raise InputError("--resume and --force together: --resume finishes the kept parts, --force discards them; choose one")
    from robowing.experiments.protocol import load_protocol

    protocol = load_protocol(args.protocol).with_motion_files(args.kinematics, args.wing_shape)
    if args.seed is not None:
        protocol = protocol.with_seed(args.seed)
    if args.aero is not None:
        from dataclasses import replace

        from robowing.kinematics.config import require_choice
        from robowing.rig.model import aero_model_names

        protocol = replace(protocol, aero=require_choice("aero", args.aero, aero_model_names()))
    # Checked before any run is played; the sweep writes it (experiments.sweep) atomically.
    out = check_output_file(args.out if args.out is not None else default_output(protocol), "--out")
    try:
        with sigterm_as_interrupt():  # SIGTERM keeps the parts like Ctrl-C, and exits 143
            result = run_sweep(protocol, out, workers=args.workers, resume=args.resume, force=args.force, progress=not args.quiet, viewer_rate=args.viewer_rate)
    except KeyboardInterrupt as exc:
        parts = parts_dir(out)
        print(one_line(f"robowing sweep: {kept_runs(parts)} of {len(protocol.runs)} runs kept in {parts}; run again with --resume to finish"), file=sys.stderr)
        return exc.exit_status if isinstance(exc, Terminated) else 130  # one line for Ctrl-C too
    except SweepFailed as exc:
        print(one_line(f"robowing sweep: failed: {exc}"), file=sys.stderr)
        return 1
    if result.already_complete:
        print(one_line(f"{result.path}: {protocol.name} is complete ({result.n_runs} runs, seed {protocol.seed}); nothing to run"))
        return 0
    sweep = read_sweep(result.path, channels=())
    print(f"{protocol.name}: {result.n_runs} runs (seed {protocol.seed}); stroke-averaged pair loads, measured and true")
    print(format_table(summary_rows(sweep)))
    size_mb = result.path.stat().st_size / 1e6
    reused = f", {len(result.reused)} from earlier parts" if result.reused else ""
    print(f"wrote {result.path} ({size_mb:.1f} MB) in {result.elapsed_s:.1f} s: {len(result.executed)} runs played{reused}")
    return 0
