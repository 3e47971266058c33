"""A small sweep (the CI protocol: a few frequencies and rates per axis) and its fitted FCT slopes.

The slope of the FCT against the stroke plane's angular velocity, with its 95 % confidence
interval and its ratio to the derived model, for each rotation axis. The files
go to a temporary directory. Run: ``python examples/02_sweep_and_fit.py`` (about 5 s on 2 cores).
"""

import tempfile
from pathlib import Path

import robowing

with tempfile.TemporaryDirectory() as tmp:
    sweep = robowing.sweep("ci_reduced", Path(tmp) / "ci.mcap", seed=0)
    print(f"{sweep.n_runs} runs into {sweep.path.name} in {sweep.elapsed_s:.1f} s")

    fit = robowing.fit(sweep)
    for axis in ("roll", "pitch", "yaw"):
        lo, hi = fit.ci95(axis)
        unit = fit.block(axis)["unit"]
        print(f"{axis:5}: slope {fit.slope(axis):.3f} {unit} (95 % CI {lo:.3f} to {hi:.3f}), "
              f"measured / derived {fit.ratio(axis, model='derived'):.2f}")

    # The stroke averages behind the fits, one row per run (the JSON report's "runs").
    runs = fit.report["runs"]
    print(f"first run: {runs[0]['run_id']}, measured torque {runs[0]['torque_measured_Nmm']} N·mm")
    # fit.write_figures(directory) draws the paper's Figs 4-9 (PNG; formats=("png", "svg") for both; a few s);
    # fit.write_json(path) writes the report `robowing fit --json` writes.
