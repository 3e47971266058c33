"""``robowing flight``: free flight of a hovering insect, its periodic hover and Floquet stability.

Trims the periodic hover of ``--species`` on the free-flight model (``flight``),
computes the Floquet exponents of the orbit, the averaged and the analytic eigenvalues, flies
``--wingbeats`` from the trim plus ``--perturb`` and measures each mode's rate from the flight.
``--out`` logs the flight to MCAP, ``--save`` writes a rerun recording, ``--figures`` the rate
comparison (docs/flight.md). ``--control lqr`` adds the hover loop (``--design``,
``--latency-wingbeats``; ``--reach`` its region of attraction), ``--ensemble N`` many flights in
one batch (docs/control.md §5); a flight estimated over 1 h or 10 GB needs ``--yes``. The flight
is :func:`robowing.api.flights.fly` (``robowing.fly`` in Python); this module checks the outputs,
calls it, writes them and prints.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from robowing.experiments.progress import Stages
from robowing.kinematics.config import InputError

_LIFT_CONTROLS = {"amplitude": "stroke_amplitude_rad", "alpha": "alpha_mid_rad"}  # the API's LIFT_CONTROLS


def add_parser(sub) -> None:
    p = sub.add_parser("flight", help="free flight, periodic hover (trim) and Floquet stability against the averaged model")
    p.add_argument("--species", default="drosophila", help="species file in data/species or a path (default: drosophila)")
    p.add_argument("--wingbeats", type=int, default=30, help="wingbeats of free flight from the perturbed trim (default 30)")
    p.add_argument("--perturb", default=None, help="STATE=VALUE,... over u v w [m/s], p q r [rad/s], phi theta [rad] (or phi_deg, theta_deg); default: 1e-6 of every state's scale")
    p.add_argument("--steps", type=int, default=32, help="RK4 steps per wingbeat, aligned to the reversals (default 32)")
    p.add_argument("--lift-control", default="amplitude", choices=tuple(_LIFT_CONTROLS), help="control trimmed for weight support with the mean stroke angle (default amplitude)")
    p.add_argument("--control", default="none", choices=("none", "lqr"), help="lqr: also fly the closed loop, an LQR on the averaged model acting once per wingbeat through the wing kinematics (docs/control.md)")
    p.add_argument("--design", default="map", choices=("map", "averaged"), help="with --control lqr: the plant the LQR is designed on: the stroboscopic map's Jacobians at the trim (default) or the averaged model; both are reported")
    p.add_argument("--latency-wingbeats", type=int, default=1, help="with --control lqr: wingbeats between a measurement and the wings playing the command made from it, designed for and flown (default 1; 0-8)")
    p.add_argument("--reach", action="store_true", help="with --control lqr: region-of-attraction sweep over initial roll, pitch, yaw rate and velocities, flown as one batched ensemble (docs/control.md)")
    p.add_argument("--ensemble", type=int, default=None, help="fly N flights at once (batched), each from --perturb plus a draw of --perturb-spread; with --control lqr in closed loop")
    p.add_argument("--perturb-spread", default=None, help="with --ensemble: STATE=SD,... standard deviations of a normal spread of the initial state (--perturb's grammar)")
    p.add_argument("--seed", type=int, default=0, help="with --ensemble: random seed of the spread (default 0)")
    p.add_argument("--yes", action="store_true", help="go ahead when the estimated time (1 h) or disk (10 GB) is over the threshold")
    p.add_argument("--wake", default="off", choices=("off", "frozen"), help="the rig's wake: off (default), or evaluated on the periodic orbit and held fixed there")
    p.add_argument("--aero", default=None, metavar="NAME", help="aerodynamic model of data/models/aero.toml, or 'species' for the species file's own (default dickinson1999; another skips the virtual rig, which plays the rig's configuration)")
    p.add_argument("--no-virtual", action="store_true", help="skip the virtual-rig derivative matrix")
    p.add_argument("--kinematics", default=None, metavar="SET", help="wing motion flown: sinusoid (default: the species file's amplitude and angle of attack), measured (the species file's measured set), or a FLUSI/WABBIT kinematics .ini (docs/kinematics_files.md)")
    p.add_argument("--wing-shape", default=None, metavar="FILE.ini", help="FLUSI/WABBIT wing-shape file: its outline replaces the species' beta planform (area and r1, r2 become the outline's)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, help="MCAP file for the flight time series")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    p.add_argument("--save", default=None, help="rerun recording (.rrd) of the body and its flapping wings")
    p.add_argument("--figures", default=None, help="directory for the rate-comparison figure")
    p.set_defaults(func=run)


def run(args) -> int:
    from robowing.api.flights import check_flight_options, fly
    from robowing.experiments.output_files import check_output_dir, check_output_file
    from robowing.flight.report import format_report
    from robowing.flight.simulate import parse_perturbation

    # Before the cost estimate, which takes these counts: a huge --wingbeats gets its range, not --yes.
    check_flight_options(
        wingbeats=args.wingbeats, steps=args.steps, control=args.control, latency_wingbeats=args.latency_wingbeats, reach=args.reach,
        ensemble=args.ensemble, perturb_spread=args.perturb_spread, spell=lambda name: "--" + name.replace("_", "-"),
    )  # fmt: skip
    # Every output checked before the flight is flown (experiments.output_files).
    for opt, val, suffix in (("--out", args.out, ".mcap"), ("--save", args.save, ".rrd")):
        if val is not None:
            check_output_file(val, opt, suffix=suffix)
    if args.out and Path(args.out).exists() and not args.force:
        raise InputError(f"--out {args.out}: exists (not overwritten; remove it or pass --force)")
    if args.figures:
        check_output_dir(args.figures, "--figures")
    dx = parse_perturbation(args.perturb) if args.perturb else None
    _check_cost(args)
    with Stages("flight", not args.quiet) as say:
        res = fly(
            args.species, wingbeats=args.wingbeats, perturb=dx, steps=args.steps, lift_control=args.lift_control,
            control=args.control, wake=args.wake, virtual=not args.no_virtual, kinematics=args.kinematics,
            wing_shape=args.wing_shape, design=args.design, latency_wingbeats=args.latency_wingbeats, reach=args.reach,
            ensemble=args.ensemble, perturb_spread=args.perturb_spread, seed=args.seed, aero=args.aero, progress=say,
        )  # fmt: skip
        rep = res.report
        outputs = {}
        if args.out:
            say(f"writing {args.out}")
            outputs["mcap"] = str(res.write_mcap(args.out, force=args.force))
        if args.save:
            say(f"writing {args.save}")
            outputs["rrd"] = str(res.write_recording(args.save))
        if args.figures:
            say(f"drawing the figures into {args.figures}")
            outputs["figures"] = [str(p) for p in res.write_figures(args.figures)]
    rep["outputs"] = outputs
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        print(format_report(rep))
        o = rep["flight"]["outcome"]
        if o["status"] != "ok":
            print(f"flight: {o['status']} at wingbeat {o['wingbeat']}: {o['reason']}")
        if "closed_loop" in rep:
            _print_closed_loop(rep)
        if "ensemble" in rep:
            e = rep["ensemble"]
            print(f"\nensemble: {e['flights']} flights, outcomes {e['outcomes']}; scaled deviation at the end (median, max) {_fmt(e['final_scaled_deviation']['median'])}, {_fmt(e['final_scaled_deviation']['max'])}; {e['timings_s']['total']:.1f} s")
        if "reach" in rep:
            print("\nregion of attraction (largest initial perturbation recovered to within 2 deg of level, every smaller one too):")
            for axis, v in rep["reach"]["axes"].items():
                print(f"  {axis} [{v['unit']}]: +{_fmt(v['reach_positive'])} / -{_fmt(v['reach_negative'])}")
        for k, v in outputs.items():
            for path in v if isinstance(v, list) else [v]:  # one path a line, never a Python list
                print(f"{k}: {path}")
    return 0


def _check_cost(args) -> None:
    """Estimate the flight's time and disk before any work (``simulate.estimate_flight_cost``):
    over a threshold, one warning line on stderr and, without ``--yes``, exit 2."""
    from robowing.flight.simulate import COST_THRESHOLDS, estimate_flight_cost

    n = args.ensemble or 1
    est = estimate_flight_cost(args.wingbeats, args.steps, n_flights=n, logged=bool(args.out or args.save), closed_loop=args.control == "lqr")
    if not est["over"]:
        return
    msg = (
        f"--wingbeats {args.wingbeats}: estimated {est['time_s'] / 3600:.2g} h and {est['disk_bytes'] / 1e9:.2g} GB "
        f"(thresholds {COST_THRESHOLDS['time_s'] / 3600:.0f} h, {COST_THRESHOLDS['disk_bytes'] / 1e9:.0f} GB)"
    )
    if not args.yes:
        raise InputError(msg + "; pass --yes to go ahead")
    print(f"robowing flight: warning: {msg}; going ahead (--yes)", file=sys.stderr)


def _print_closed_loop(rep) -> None:
    c, k = rep["closed_loop"], rep["controller"]
    mu = ", ".join(f"{abs(complex(*z)):.4f}" for z in c["multipliers"])
    ts = c["settling_time_s"]
    print(f"\nclosed loop, LQR on {', '.join(k['inputs'])} (once per wingbeat, kinematic offsets only):")
    print(f"  design on the {c['design']} plant, latency {c['latency_wingbeats']} wingbeat(s)")
    print(f"  |multipliers| of the nonlinear closed-loop map: {mu}  ({'stable' if c['stable'] else 'UNSTABLE'})")
    for kind, v in c["designs"].items():
        g, dm = v["gain_margin"], v["delay_margin"]
        gm = "none" if g.get("upper") is None and g.get("lower") is None else f"[{_fmt(g.get('lower'))}, {_fmt(g.get('upper'))}]"
        print(f"  {kind} design on the map: max |mu| {v['largest_multiplier_modulus']:.4f}, gain margin {gm}, delay margin {dm['wingbeats']} wingbeat(s)")
    o = c["flight"]["outcome"]
    print(f"  flight: {o['status']}" + (f" at wingbeat {o['wingbeat']}: {o['reason']}" if o["status"] != "ok" else "") + f"; saturated wingbeats {c['saturated_wingbeats']['wingbeats_any']} of {c['saturated_wingbeats']['commands']}")
    when = "not within the run" if ts is None else f"{ts * 1e3:.1f} ms ({c['settling_time_wingbeats']:.1f} wingbeats)"
    print(f"  settling time: {when}")
    print("  peak offsets [deg]: " + ", ".join(f"{n} {v:.3g}" for n, v in c["peak_offsets_deg"].items()))


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.3g}"
