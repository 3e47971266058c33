"""Benchmark: every command of issue 29 timed as a whole process, as a user waits for it.

Each command is started as ``python -m robowing ...`` in a fresh process (interpreter start,
imports, the work, the output written) and timed from start to exit; the figure is the median
over ``--repeats`` (default 5; ``--quick`` is 1 repeat for a look). The commands, in order:

* ``--version``;
* ``run --axis pitch --freq 0.35 --omega 8 --json``;
* ``sweep`` (the default protocol, 42 runs, ``--workers 2 --quiet``): its file is the SWEEP the
  next commands read, and its size is reported;
* ``fit SWEEP --json F``, and ``fit SWEEP --json F --figures D``;
* ``flight --json``;
* ``view SWEEP --axis pitch --freq 0.35 --omega 8 --save R.rrd``.

With ``--ablation`` the ablation sweep's file size is measured too (168 runs, once: it is a
size, not a time).

Side by side with a base checkout (``--base DIR``): the base runs with its own code, every
command alternately base then this checkout, repeat by repeat, so both see the same minutes of a
shared machine. The base's interpreter is ``--base-python PY`` (its own venv, the honest
comparison: ``python -m venv V && V/bin/pip install -e DIR``), else this interpreter. Every
checkout runs with ``PYTHONPATH=<its root>`` (``robowing/__init__.py`` maps a checkout's
folders when imported from it), so its own code runs whatever the interpreter has installed. Each
measurement records the 1-minute load average when it starts, the CPU time of the process and
the workers it waited for (``ru_utime + ru_stime``), and the largest resident set of its process
tree (``ru_maxrss`` from ``wait4``: the largest single process, workers included).

    python benchmarks/bench_commands.py --json
    python benchmarks/bench_commands.py --quick
    python benchmarks/bench_commands.py --base /work/wt-base --base-python /work/venv-base/bin/python --json

Targets (issue 29, medians on 2 cores): --version <= 0.15 s; run <= 0.5 s; default sweep
<= 1.2 s; fit with figures <= 2.5 s; flight <= 2.5 s; view <= 0.8 s; default sweep file <= 25 MB.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TARGETS_S = {"version": 0.15, "run": 0.5, "sweep": 1.2, "fit": None, "fit_figures": 2.5, "flight": 2.5, "view": 0.8}
TARGET_SWEEP_MB = 25.0


def commands(work: Path) -> list[tuple[str, list[str]]]:
    """The commands of the issue's table, their outputs in ``work`` (one folder per checkout)."""
    sweep = str(work / "sweep.mcap")
    return [
        ("version", ["--version"]),
        ("run", ["run", "--axis", "pitch", "--freq", "0.35", "--omega", "8", "--json"]),
        ("sweep", ["sweep", "--out", sweep, "--workers", "2", "--quiet", "--force"]),
        ("fit", ["fit", sweep, "--json", str(work / "fit.json")]),
        ("fit_figures", ["fit", sweep, "--json", str(work / "fit_fig.json"), "--figures", str(work / "figures")]),
        ("flight", ["flight", "--json"]),
        ("view", ["view", sweep, "--axis", "pitch", "--freq", "0.35", "--omega", "8", "--save", str(work / "view.rrd")]),
    ]


class Checkout:
    """One checkout's interpreter and environment for ``python -m robowing``."""

    def __init__(self, name: str, root: Path, python: str | None, work: Path):
        self.name, self.root, self.work = name, root, work
        self.python = python or sys.executable
        self.env = dict(os.environ)
        self.env.setdefault("MPLBACKEND", "Agg")
        # The checkout's own code whatever the interpreter has installed (robowing/__init__.py
        # maps the root's folders when imported from it).
        self.env["PYTHONPATH"] = str(root) + os.pathsep + self.env.get("PYTHONPATH", "")
        work.mkdir(parents=True, exist_ok=True)

    def time(self, argv: list[str]) -> dict:
        load_1min = os.getloadavg()[0]
        t0 = time.perf_counter()
        # cwd is the outputs' folder, never a checkout root (that would put its code on sys.path).
        proc = subprocess.Popen([self.python, "-m", "robowing", *argv], cwd=self.work, env=self.env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        stderr = proc.stderr.read().decode(errors="replace")
        proc.stderr.close()
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise SystemExit(f"bench_commands: {self.name}: robowing {' '.join(argv)} failed ({proc.returncode}): {stderr.strip()[-500:]}")
        # CPU of the process and the workers it waited for: what the command costs whatever else
        # runs on the machine (the wall time is what a user waits; it moves with the load).
        cpu = usage.ru_utime + usage.ru_stime
        return {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "load_1min": round(load_1min, 2), "peak_rss_MB": round(usage.ru_maxrss * 1024 / 1e6, 1)}


def _summary(samples: list[dict]) -> dict:
    return {
        "median_s": round(statistics.median(s["wall_s"] for s in samples), 3),
        "wall_s": [s["wall_s"] for s in samples],
        "median_cpu_s": round(statistics.median(s["cpu_s"] for s in samples), 3),
        "load_1min": [s["load_1min"] for s in samples],
        "peak_rss_MB": max(s["peak_rss_MB"] for s in samples),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs of each command (default 5)")
    ap.add_argument("--quick", action="store_true", help="one run of each command")
    ap.add_argument("--base", type=Path, help="a base checkout to time side by side")
    ap.add_argument("--base-python", help="the base's interpreter (its own venv); default: this one with PYTHONPATH=BASE")
    ap.add_argument("--only", help="comma-separated command keys (version,run,sweep,fit,fit_figures,flight,view)")
    ap.add_argument("--ablation", action="store_true", help="also the ablation sweep's file size")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    if repeats < 1:
        ap.error("--repeats must be at least 1")
    with tempfile.TemporaryDirectory(prefix="bench_commands-") as tmp:
        checkouts = []
        if args.base is not None:
            checkouts.append(Checkout("base", args.base.resolve(), args.base_python, Path(tmp) / "base"))
        checkouts.append(Checkout("this", ROOT, None, Path(tmp) / "this"))
        keys = args.only.split(",") if args.only else [k for k, _ in commands(Path(tmp))]
        needs_sweep = any(k in ("fit", "fit_figures", "view") for k in keys) and "sweep" not in keys
        results: dict[str, dict] = {c.name: {} for c in checkouts}
        if needs_sweep:  # the file the readers read, written once by each checkout's own sweep
            for c in checkouts:
                c.time(dict(commands(c.work))["sweep"])
        for key in keys:
            samples = {c.name: [] for c in checkouts}
            for _ in range(repeats):
                for c in checkouts:  # alternately: the same minutes for both
                    samples[c.name].append(c.time(dict(commands(c.work))[key]))
            for c in checkouts:
                results[c.name][key] = _summary(samples[c.name])
        sizes = {}
        for c in checkouts:
            sweep = c.work / "sweep.mcap"
            sizes[c.name] = {"sweep_MB": round(sweep.stat().st_size / 1e6, 2) if sweep.exists() else None}
            if args.ablation:
                out = c.work / "ablation.mcap"
                c.time(["sweep", "--protocol", "cheng_deng_2010_ablation", "--out", str(out), "--workers", "2", "--quiet", "--force"])
                sizes[c.name]["ablation_sweep_MB"] = round(out.stat().st_size / 1e6, 2)
    report = {
        "cpus": os.cpu_count(),
        "repeats": repeats,
        "checkouts": {c.name: {"root": str(c.root), "python": c.python} for c in checkouts},
        "targets_s": TARGETS_S,
        "target_sweep_MB": TARGET_SWEEP_MB,
        "results": results,
        "file_sizes": sizes,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    names = [c.name for c in checkouts]
    print(f"{'command':<12}" + "".join(f"{n + ' median [s]':>18}" for n in names) + f"{'target':>9}  load (1 min)")
    for key in keys:
        target = TARGETS_S.get(key)
        loads = ", ".join(f"{x:.1f}" for n in names for x in results[n][key]["load_1min"])
        print(f"{key:<12}" + "".join(f"{results[n][key]['median_s']:>18.2f}" for n in names)
              + f"{(f'{target:.2f}' if target else '-'):>9}  {loads}")
    for n in names:
        print(f"{n}: sweep file {sizes[n]['sweep_MB']} MB" + (f", ablation {sizes[n].get('ablation_sweep_MB')} MB" if args.ablation else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
