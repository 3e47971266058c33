"""Benchmark: the rig compute for the paper's whole protocol, exact span integration against the strip model.

3 axes × 14 conditions (frequency sweep 0.15–0.45 Hz at 8°/s, ω sweep 2–14°/s at 0.4 Hz), both
wings played on the apparatus (the left one mirrored), in oil and in air, 1 kHz, 3 strokes per
run (2 symmetric + 1 measured): per condition what ``experiments.procedure.run_rig`` does —
the trajectory, the envelope check, the hydrodynamics and the body loads, for both wings and
both fluids (a pitch run is its own mirror image, so its left wing gets the right wing's play,
as in every sweep; ``time_samples_x_wings`` counts both wings). Measured side by side in the
same call:

* the protocol with the default span integration (exact for every one of these runs: the plane
  turns about its origin) and with the 40-strip model forced (``span_integration="strips"``),
  medians over ``--repeats`` on a pool of ``--workers`` processes started (and warmed) once;
* the same plus the sensor chain and the air tare (``measure_runs``: gauges, noise, anti-alias
  filter, ADC, calibration, tare, low-pass) with the default path;
* the force step alone, ``simulate`` of one wing in one fluid on a prebuilt 20 000-sample
  trajectory, CPU time per time sample (median and best of 31 calls after 12 untimed ones):
  exact, strips, and the scalar reference (rig/reference.py, on 25 samples, 40 strips);
* the peak traced memory of the longest condition (tracemalloc, numpy allocations included).

Every process (this one and the workers) runs ``rig.allocator.tune_allocator`` first, as it
sets one BLAS thread: glibc's default thresholds page-fault every run's arrays in afresh (a
third of the force step's CPU time here, a tenth of the protocol's in this pool).
``--default-malloc`` measures without it.

    python benchmarks/bench_protocol.py [--repeats 3] [--workers 2] [--json] [--default-malloc]

The machine is shared: the load average is printed with the numbers.
"""

from __future__ import annotations

import os

# One BLAS thread per process: the workers are the parallelism, and a multi-threaded BLAS
# fighting them for two cores made the first eigenproblem of each process (the wing's
# Gauss–Legendre nodes) take up to 0.7 s instead of 13 ms.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from robowing.experiments.condition import RunCondition  # noqa: E402
from robowing.experiments.procedure import measure_runs, run_rig  # noqa: E402
from robowing.kinematics.trajectory import trajectory_at  # noqa: E402
from robowing.rig.allocator import tune_allocator  # noqa: E402
from robowing.rig.fluid import load_fluid  # noqa: E402
from robowing.rig.model import RigConfig, load_rig_config, simulate  # noqa: E402
from robowing.rig.reference import reference_wrench  # noqa: E402
from robowing.rig.wing import load_wing  # noqa: E402

FREQS = (0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45)
OMEGAS = (2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0)
MODES = ("auto", "strips", "sensor")


def conditions() -> list[RunCondition]:
    out = []
    for axis in ("roll", "pitch", "yaw"):
        out += [RunCondition(axis, n, 8.0, n_trailing=0) for n in FREQS]
        out += [RunCondition(axis, 0.4, w, n_trailing=0) for w in OMEGAS]
    # Longest first, so that the pool's last tasks are short.
    return sorted(out, key=lambda c: -c.motion().duration_s)


@functools.cache
def _strips_config() -> RigConfig:
    """The rig configuration with the strip model forced, read once per process."""
    return replace(load_rig_config(), span_integration="strips")


def run_condition(task: tuple[RunCondition, str]) -> tuple[int, float]:
    """(time samples × wings, CPU seconds) of one condition, played as
    ``experiments.procedure.run_rig`` does."""
    cond, mode = task
    cpu0 = time.process_time()
    # None: the rig configuration run_rig reads for every run (once per process, as in a sweep).
    runs = run_rig(cond, config=_strips_config() if mode == "strips" else None)
    if mode == "sensor":
        measure_runs(runs, seed=0)
    return 2 * runs.t_s.size, time.process_time() - cpu0


def _warm(tuned: bool = True) -> None:
    """Set up a worker as the parent (the allocator) and fill its caches (the wing's quadrature
    and moments, scipy's filters)."""
    if tuned:
        tune_allocator()
    run_condition((RunCondition("roll", 0.45, 8.0, n_trailing=0, sample_rate_hz=250.0), "sensor"))


def protocol(pool, mode: str) -> tuple[float, float, int]:
    """(wall seconds, CPU seconds summed over the workers, time samples × wings)."""
    tasks = [(c, mode) for c in conditions()]
    t0 = time.perf_counter()
    done = list(pool.map(run_condition, tasks)) if pool is not None else list(map(run_condition, tasks))
    return time.perf_counter() - t0, sum(c for _, c in done), sum(n for n, _ in done)


FORCE_STEP_WARMUP = 12
FORCE_STEP_REPEATS = 31


def force_step_ns() -> dict:
    """ns per time sample and wing of ``simulate`` (one wing, one fluid): exact and strips, the
    median (and the best) of ``FORCE_STEP_REPEATS`` calls after ``FORCE_STEP_WARMUP`` untimed
    ones; the scalar reference.

    The warm-up matters: a process's first ~10 calls run at 1.5–3× the steady cost while the C
    allocator's heap grows to the run's working set (page faults), so a best of the first 7
    (this benchmark before) measured that growth as much as the force step."""
    wing, oil = load_wing(), load_fluid("oil")
    spec = RunCondition("roll", 0.35, 8.0, n_trailing=0).motion()
    traj = trajectory_at(spec, np.linspace(0.0, spec.duration_s, 20000))
    out = {}
    for name, cfg in (("exact", RigConfig()), ("strips", RigConfig(span_integration="strips"))):
        for _ in range(FORCE_STEP_WARMUP):
            simulate(traj, wing, oil, cfg, sides=("right",))
        times = []
        for _ in range(FORCE_STEP_REPEATS):
            t0 = time.process_time()  # CPU time: the shared machine's load inflates wall time most
            simulate(traj, wing, oil, cfg, sides=("right",))
            times.append(time.process_time() - t0)
        out[name] = statistics.median(times) / traj.t_s.size * 1e9
        out[name + "_best"] = min(times) / traj.t_s.size * 1e9
    short = trajectory_at(spec, np.linspace(2.0, 3.0, 25) / 0.35 + 1e-3)
    t0 = time.process_time()
    reference_wrench(short, wing, oil, "right", RigConfig(n_strips=40))
    out["reference"] = (time.process_time() - t0) / short.t_s.size * 1e9
    return out


def peak_memory_MiB() -> float:
    tracemalloc.start()
    run_condition((RunCondition("roll", 0.15, 8.0, n_trailing=0), "auto"))  # the longest run
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 2**20


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--default-malloc", action="store_true", help="leave the C allocator's thresholds at their defaults")
    args = ap.parse_args(argv)
    tuned = False if args.default_malloc else tune_allocator()
    load_before = os.getloadavg()[0]
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(args.workers, initializer=_warm, initargs=(tuned,)) if args.workers > 1 else None
    if pool is not None:
        list(pool.map(int, range(args.workers)))  # start and warm every worker
    else:
        _warm(tuned)
    pool_start_s = time.perf_counter() - t0
    walls = {m: [] for m in MODES}
    cpus = {m: [] for m in MODES}
    samples = 0
    for _ in range(args.repeats):
        for mode in MODES:  # interleaved, so that the machine's load changes hit each alike
            wall, cpu, samples = protocol(pool, mode)
            walls[mode].append(wall)
            cpus[mode].append(cpu)
    if pool is not None:
        pool.shutdown()
    step = force_step_ns()
    med = {m: statistics.median(w) for m, w in walls.items()}
    cpu = {m: statistics.median(c) for m, c in cpus.items()}
    summary = {
        "conditions": len(conditions()),
        "workers": args.workers,
        "cpus": os.cpu_count(),
        "repeats": args.repeats,
        "time_samples_x_wings": samples,
        "span_integration": "exact",
        "allocator_tuned": tuned,
        "wall_s": med["auto"],
        "wall_s_all": [round(w, 3) for w in walls["auto"]],
        "strip_model_wall_s": med["strips"],
        "strip_model_wall_s_all": [round(w, 3) for w in walls["strips"]],
        "speedup_vs_strip_model": med["strips"] / med["auto"],
        "with_sensor_chain_wall_s": med["sensor"],
        "with_sensor_chain_wall_s_all": [round(w, 3) for w in walls["sensor"]],
        # CPU seconds summed over the workers: what wall_s x workers would be on an idle machine.
        "cpu_s": cpu["auto"],
        "strip_model_cpu_s": cpu["strips"],
        "with_sensor_chain_cpu_s": cpu["sensor"],
        "protocol_cpu_ns_per_sample_wing": cpu["auto"] / samples * 1e9,
        "pool_start_s": pool_start_s,
        "protocol_ns_per_sample_wing_x_workers": med["auto"] * args.workers / samples * 1e9,
        "per_sample_wing_ns": step["exact"],
        "per_sample_wing_ns_best": step["exact_best"],
        "strip_model_per_sample_wing_ns": step["strips"],
        "strip_model_per_sample_wing_ns_best": step["strips_best"],
        "force_step_speedup_vs_strip_model": step["strips"] / step["exact"],
        "scalar_reference_per_sample_wing_ns": step["reference"],
        "speedup_vs_scalar_reference": step["reference"] / step["exact"],
        "peak_traced_memory_MiB": peak_memory_MiB(),
        "load_average_1min": [round(load_before, 2), round(os.getloadavg()[0], 2)],
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"protocol: {summary['conditions']} conditions x 2 wings x 2 fluids, {samples} time samples x wings, 1 kHz, {args.workers} worker(s)")
    print(f"  exact span (default)   {med['auto']:.2f} s median of {args.repeats} ({', '.join(f'{w:.2f}' for w in walls['auto'])})")
    print(f"  40-strip model         {med['strips']:.2f} s ({', '.join(f'{w:.2f}' for w in walls['strips'])}): {summary['speedup_vs_strip_model']:.1f}x")
    print(f"  + sensor chain, tare   {med['sensor']:.2f} s ({', '.join(f'{w:.2f}' for w in walls['sensor'])})")
    print(f"  CPU summed over workers: exact {cpu['auto']:.2f} s, strips {cpu['strips']:.2f} s, with the sensor chain {cpu['sensor']:.2f} s")
    print(f"  pool start and warm-up {pool_start_s:.2f} s (not in the figures above)")
    print(
        f"force step (simulate, one wing, one fluid; median, best): exact {step['exact']:.0f}, {step['exact_best']:.0f} ns; "
        f"strips {step['strips']:.0f}, {step['strips_best']:.0f} ns ({summary['force_step_speedup_vs_strip_model']:.1f}x); "
        f"scalar reference {step['reference'] / 1e3:.0f} us per time sample ({summary['speedup_vs_scalar_reference']:.0f}x)"
    )
    print(f"peak traced memory of the longest run: {summary['peak_traced_memory_MiB']:.0f} MiB; load average {summary['load_average_1min']}; allocator tuned: {tuned}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
