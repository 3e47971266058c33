"""Write tests/data/sweep_format2.mcap with the format-2 writer (commit c9c2c0b), and the SHA-256
of every array its reader returns (tests/data/sweep_format2.json). Run from a c9c2c0b checkout:
    cd CHECKOUT_OF_c9c2c0b && python /path/to/tests/data/make_sweep_format2.py tests/data
"""
import hashlib, json, sys
from pathlib import Path
import numpy as np
sys.path.insert(0, str(Path.cwd() / "tests"))
from test_mcap_log import synthetic_record
from robowing.experiments.condition import RunCondition
from robowing.experiments.procedure import measure
from robowing.experiments.log import write_sweep, read_sweep, FORMAT

out = Path(sys.argv[1])
assert FORMAT == "robowing-sweep/2"
measured = measure(RunCondition(axis="roll", freq_hz=2.0, omega_deg_s=8.0, n_trailing=0, n_symmetric=1, sample_rate_hz=105.0), seed=3).to_record("roll-2Hz-105Hz")
records = [synthetic_record("a", 0, n=40), measured]
ids = [r.run_id for r in records]
path = write_sweep(out / "sweep_format2.mcap", records, {"protocol": {"name": "format2-fixture"}, "run_ids": ids, "seed": 3},
                   seeds=[{"run_seed": k} for k in range(2)])
sweep = read_sweep(path)
digests = {r.run_id: {"t_s": hashlib.sha256(r.t_s.tobytes()).hexdigest(),
                      **{k: [str(v.dtype), list(v.shape), hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest()] for k, v in r.channels.items()},
                      "_summary": hashlib.sha256(json.dumps(r.summary, sort_keys=True).encode()).hexdigest(),
                      "_encodings": sorted(r.encodings)}
           for r in sweep.runs}
(out / "sweep_format2.json").write_text(json.dumps({"written_by": "robowing c9c2c0b (format robowing-sweep/2), tests/data/make_sweep_format2.py", "runs": digests}, indent=1, sort_keys=True) + "\n")
print(path.stat().st_size)
