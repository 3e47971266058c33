"""Benchmark: ``robowing sweep`` end to end — the paper's protocol, the rig, the sensor chain and
the MCAP write — as a user runs it.

Each repeat starts ``python -m robowing sweep --out <tmp> --workers N --quiet`` in a fresh
process (interpreter start, imports, protocol check, the 42 runs in N worker processes, the
merge into one file, the summary table read back through the log reader) and reports:

* wall time: the median over repeats (and each repeat);
* peak memory: the largest resident set of any one process (``ru_maxrss`` of the waited-for
  process tree) and, when ``psutil`` is installed, the peak of the whole tree's summed RSS,
  sampled every 20 ms;
* the output's size, and where its bytes go (:func:`size_by_kind`, read from the file's MCAP
  summary: the array channels' chunks, the viewer copies' chunks and message indexes, the 3-D
  scene's, and everything else — channel records, metadata, schemas, the summary).

    python benchmarks/bench_sweep.py [--workers 2] [--repeats 3] [--protocol cheng_deng_2010]

The default sweep's file (format 3, docs/log_format.md): 22.9 MB (42.2 MB in format 2): arrays
15.2 MB, viewer copies 1.9 + 1.0 MB, scene 1.4 + 0.6 MB, the rest 2.7 MB.

Target (issue 13): at most 2.5 s on 2 cores (4.7 s before the merge copied the parts, ~1.9 s
now; the VM's speed drifts by ~25 % within an hour: docs/rig_model.md "Fourth pass"), the
largest process at most 247 MB.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tree_rss(proc) -> int:
    try:
        import psutil
    except ImportError:
        return 0
    try:
        p = psutil.Process(proc.pid)
        procs = [p, *p.children(recursive=True)]
    except psutil.Error:
        return 0
    total = 0
    for q in procs:
        try:
            total += q.memory_info().rss
        except psutil.Error:
            pass
    return total


def size_by_kind(path: Path) -> dict[str, float]:
    """[MB] the file's bytes by the role of their channels (``array``/``time``, ``plot``,
    ``scene``): compressed chunks and message indexes; ``other`` is the rest."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    role = {cid: c.metadata.get("role", "?") for cid, c in summary.channels.items()}
    out: dict[str, float] = {}
    for ci in summary.chunk_indexes:
        kinds = {role[c] for c in ci.message_index_offsets}
        kind = "array" if kinds <= {"array", "time"} else "/".join(sorted(kinds))
        out[f"{kind}_chunks_MB"] = out.get(f"{kind}_chunks_MB", 0.0) + ci.chunk_length / 1e6
        out[f"{kind}_message_indexes_MB"] = out.get(f"{kind}_message_indexes_MB", 0.0) + ci.message_index_length / 1e6
    out["other_MB"] = path.stat().st_size / 1e6 - sum(out.values())
    return {k: round(v, 3) for k, v in out.items()}


def run_once(protocol: str, workers: int, out: Path) -> dict:
    cmd = [sys.executable, "-m", "robowing", "sweep", "--protocol", protocol, "--out", str(out), "--workers", str(workers), "--quiet", "--force"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=out.parent, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    peak_tree = 0
    while proc.poll() is None:
        peak_tree = max(peak_tree, _tree_rss(proc))
        time.sleep(0.02)
    wall = time.perf_counter() - t0
    stdout, stderr = proc.communicate()
    if proc.returncode != 0:
        raise SystemExit(f"bench_sweep: the sweep failed ({proc.returncode}): {stderr.strip()}")
    return {"wall_s": wall, "tree_peak_rss_MB": peak_tree / 1e6, "size_MB": out.stat().st_size / 1e6, "by_kind_MB": size_by_kind(out), "table": stdout}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--protocol", default="cheng_deng_2010")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{args.protocol}.mcap"
        for _ in range(args.repeats):
            results.append(run_once(args.protocol, args.workers, out))
    # ru_maxrss of the children: the largest single process of every tree waited for (KiB on Linux).
    largest_MB = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024 / 1e6
    summary = {
        "protocol": args.protocol,
        "workers": args.workers,
        "cpus": os.cpu_count(),
        "runs": sum(1 for line in results[-1]["table"].splitlines() if "Hz-" in line),
        "wall_s_median": statistics.median(r["wall_s"] for r in results),
        "wall_s": [round(r["wall_s"], 2) for r in results],
        "largest_process_peak_rss_MB": largest_MB,
        "tree_peak_rss_MB": max(r["tree_peak_rss_MB"] for r in results) or None,
        "file_size_MB": results[-1]["size_MB"],
        "file_by_kind_MB": results[-1]["by_kind_MB"],
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"robowing sweep --protocol {args.protocol} --workers {args.workers} ({summary['runs']} runs, {summary['cpus']} CPUs)")
        print(f"  wall time      {summary['wall_s_median']:.2f} s median of {args.repeats} ({', '.join(f'{w:.2f}' for w in summary['wall_s'])})")
        print(f"  peak memory    {largest_MB:.0f} MB largest process" + (f", {summary['tree_peak_rss_MB']:.0f} MB whole process tree" if summary["tree_peak_rss_MB"] else ""))
        print(f"  file size      {summary['file_size_MB']:.1f} MB (" + ", ".join(f"{k.removesuffix('_MB')} {v:.2f}" for k, v in summary["file_by_kind_MB"].items()) + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
