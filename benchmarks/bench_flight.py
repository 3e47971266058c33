"""Benchmark: free flight (``flight``) — one wingbeat, and trim + Floquet per species.

* one wingbeat of free flight of one insect (N fixed RK4 steps, 4N evaluations of both wings'
  blade elements and the body equations, ``FlightModel.rhs``: the fused evaluation,
  flight/fused.py): the median over repeats, for N = 32 (the CLI default) and 64; target ≤ 10 ms
  for N = 32 (the fruit fly beats in 4.6 ms: within about 2× of real time);
* one evaluation of the right-hand side for one state, fused (``rhs``) and component by
  component (``rhs_reference``, what the model evaluated before the fused path), median of
  blocks of calls;
* the same wingbeat for a batch of 25 states at once (about the monodromy's batch of 24), to show what
  batching buys;
* trim (the mean-load guess, then shooting on the stroboscopic map with the two controls) plus
  the Floquet monodromy (24 states in one batch) per species; target ≤ 10 s;
* with ``--ensemble N``: N fly flights × ``--ensemble-wingbeats`` W (default 1,000 × 50) through
  the batched ensemble engine (``flight.ensemble.fly_ensemble``, ``--workers`` processes, blocks
  of ``BLOCK`` flights), each from its own random perturbation, open loop or with
  ``--closed-loop`` under the map design with one wingbeat of latency and the limits; wall and
  CPU time (this process and its workers) and peak resident memory; target 1,000 × 50 ≤ 60 s on
  2 cores.

    python benchmarks/bench_flight.py [--repeats 5] [--steps 32] [--species drosophila bumblebee hawkmoth] [--json]
    python benchmarks/bench_flight.py --skip-single --ensemble 1000 [--ensemble-wingbeats 50] [--workers 2] [--closed-loop]

Timings on the project's shared 2-core machines vary by tens of per cent with the load.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from robowing.flight.hover import hover_monodromy, stroboscopic_map, trim
from robowing.flight.model import FlightModel
from robowing.rig.species import load_species


def _median_time(fn, repeats: int) -> tuple[float, float]:
    """Median wall time and median CPU time of this process [s] (the CPU time is what the
    code costs when the shared machine is loaded; the wall time what a user waits)."""
    fn()  # warm up (tables, caches)
    wall, cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return statistics.median(wall), statistics.median(cpu)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=32)
    ap.add_argument("--species", nargs="+", default=["drosophila", "bumblebee", "hawkmoth"])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--ensemble", type=int, default=0, help="N flights through the ensemble engine (0: skip)")
    ap.add_argument("--ensemble-wingbeats", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--closed-loop", action="store_true")
    ap.add_argument("--skip-single", action="store_true", help="only the ensemble")
    args = ap.parse_args(argv)
    if args.ensemble:
        out = {"ensemble": _bench_ensemble(args)}
        if args.skip_single:
            print(json.dumps(out, indent=1))
            return 0
    out = {"one_wingbeat_s": {}, "one_wingbeat_batch25_s": {}, "rhs_call_s": {}, "trim_plus_floquet_s": {}}
    sp = load_species("drosophila")
    m = FlightModel(sp, steps_per_wingbeat=args.steps)
    X1 = m.state13(np.zeros((1, 8)))
    for name, f, n in (("fused", m.rhs, 200), ("reference", m.rhs_reference, 50)):

        def block(f=f, n=n):
            for k in range(n):
                f(k % m.n_phase, X1)

        w, c = _median_time(block, args.repeats)
        out["rhs_call_s"][name] = {"wall": w / n, "cpu": c / n}
    for N in sorted({args.steps, 64}):
        m = FlightModel(sp, steps_per_wingbeat=N)
        x1 = np.zeros((1, 8))
        x25 = np.zeros((25, 8))
        out["one_wingbeat_s"][N] = dict(zip(("wall", "cpu"), _median_time(lambda: stroboscopic_map(m, x1), args.repeats)))
        out["one_wingbeat_batch25_s"][N] = dict(zip(("wall", "cpu"), _median_time(lambda: stroboscopic_map(m, x25), args.repeats)))
    for name in args.species:
        m = FlightModel(load_species(name), steps_per_wingbeat=args.steps)
        t, c = time.perf_counter(), time.process_time()
        tr = trim(m)
        t_trim = time.perf_counter() - t
        hover_monodromy(tr)
        out["trim_plus_floquet_s"][name] = {"total": time.perf_counter() - t, "cpu": time.process_time() - c, "trim": t_trim, "periodicity_error": tr.periodicity_error}
    if args.json or args.ensemble:
        print(json.dumps(out, indent=1))
        return 0
    for N, v in out["one_wingbeat_s"].items():
        b = out["one_wingbeat_batch25_s"][N]
        target = " (target 10 ms)" if int(N) == 32 else ""
        print(f"one wingbeat, {N} RK4 steps: {v['wall'] * 1e3:.1f} ms wall, {v['cpu'] * 1e3:.1f} ms CPU{target}; batch of 25 states: {b['wall'] * 1e3:.1f} ms wall, {b['cpu'] * 1e3:.1f} ms CPU")
    r = out["rhs_call_s"]
    print(f"one right-hand side, one state: fused {r['fused']['wall'] * 1e6:.0f} us wall, {r['fused']['cpu'] * 1e6:.0f} us CPU; component by component {r['reference']['wall'] * 1e6:.0f} us wall, {r['reference']['cpu'] * 1e6:.0f} us CPU")
    for name, v in out["trim_plus_floquet_s"].items():
        print(f"{name}: trim + Floquet {v['total']:.2f} s wall, {v['cpu']:.2f} s CPU (trim {v['trim']:.2f} s; periodic to {v['periodicity_error']:.1e}) (target 10 s)")
    return 0


def _bench_ensemble(args) -> dict:
    import resource

    from robowing.flight.ensemble import BLOCK, fly_ensemble

    m = FlightModel(load_species("drosophila"), steps_per_wingbeat=args.steps)
    tr = trim(m)
    loop = None
    if args.closed_loop:
        from robowing.flight.closed_loop import CommandLoop, map_jacobians
        from robowing.flight.lqr import LQR_INPUTS, ActuatorLimits, wingbeat_design

        Jx, Ju = map_jacobians(tr, LQR_INPUTS)
        loop = CommandLoop(wingbeat_design("map", Jx, Ju, LQR_INPUTS, m.reference_speed_m_s, m.freq_hz, 1), tr.state8, ActuatorLimits())
    rng = np.random.default_rng(0)
    P = rng.standard_normal((args.ensemble, 8)) * 0.01 * m.state_scales()
    t, c = time.perf_counter(), time.process_time()
    ch0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    e = fly_ensemble(tr, P, args.ensemble_wingbeats, loop, workers=args.workers)
    wall = time.perf_counter() - t
    ch1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = time.process_time() - c + (ch1.ru_utime - ch0.ru_utime) + (ch1.ru_stime - ch0.ru_stime)
    return {
        "flights": args.ensemble,
        "wingbeats": args.ensemble_wingbeats,
        "steps_per_wingbeat": args.steps,
        "closed_loop": bool(args.closed_loop),
        "workers": args.workers,
        "block": BLOCK,
        "wall_s": wall,
        "cpu_s": cpu,
        "peak_rss_MB_self": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "peak_rss_MB_largest_worker": ch1.ru_maxrss / 1024,
        "outcomes": {k: sum(o["status"] == k for o in e.outcomes) for k in ("ok", "left_envelope", "non_finite")},
        "target_s": 60.0,
        "timings_s": e.timings_s,
    }


if __name__ == "__main__":
    raise SystemExit(main())
