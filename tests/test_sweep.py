"""The sweep runner: reproducible bytes, parallel or not, interrupted or not; nothing lost."""

from __future__ import annotations

import concurrent.futures as cf
import errno
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robowing.experiments.log import read_sweep
from robowing.experiments.protocol import load_protocol
from robowing.experiments.record import RunRecord
from robowing.experiments.sweep import SerialExecutor, default_output, parts_dir, run_seeds, run_sweep
from robowing.kinematics.config import InputError
from conftest import protocol_toml

PROTOCOL = protocol_toml("synthetic", 11, """\
[[sweep]]
name = "spin"
axes = ["roll", "yaw"]
freq_hz = [0.3, 0.4]
omega_deg_s = 8.0

[[sweep]]
name = "push"
axes = ["x"]
freq_hz = 0.4
advance_ratio = [-0.1, 0.1]
""")
N_RUNS = 6


def synthetic_run(condition, run_id, seed, settings) -> RunRecord:
    """A cheap stand-in for the rig: seeded noise on the run's own time base."""
    spec = condition.motion()
    t = np.arange(int(round(spec.duration_s * spec.sample_rate_hz)) + 1) / spec.sample_rate_hz
    rng = np.random.default_rng(seed)
    measured = (t >= spec.measured_start_s) & (t <= spec.measured_end_s)
    torque = -1e-3 * condition.omega_deg_s * np.ones((len(t), 3)) + 1e-4 * rng.normal(size=(len(t), 3))
    force = -0.5 * condition.velocity_m_s * np.ones((len(t), 3)) + 1e-3 * rng.normal(size=(len(t), 3))
    channels = {
        "run/measured": measured,
        "pair/torque_stroke_measured_Nm": torque,
        "pair/torque_stroke_true_Nm": torque.mean(axis=0) * np.ones_like(torque),
        "pair/force_stroke_measured_N": force,
        "right/oil/gauge_V": rng.normal(size=(len(t), 6)),
        "right/oil/overload": np.zeros((len(t), 6), dtype=bool),
    }
    summary = {
        "torque_stroke_measured_mean_Nm": torque[measured].mean(axis=0).tolist(),
        "torque_stroke_true_mean_Nm": torque.mean(axis=0).tolist(),
        "force_stroke_measured_mean_N": force[measured].mean(axis=0).tolist(),
        "seed": seed,
        "settings": dict(settings),
    }
    return RunRecord(run_id=run_id, condition=condition.as_dict(), t_s=t, channels=channels, summary=summary)


def failing_run(condition, run_id, seed, settings) -> RunRecord:
    if condition.axis == "yaw":
        raise InputError("the yaw gimbal is jammed")
    return synthetic_run(condition, run_id, seed, settings)


class InterruptAfter(cf.Executor):
    """An executor that hands the first ``n`` runs to ``inner``, then acts like Ctrl-C."""

    def __init__(self, inner: cf.Executor, n: int):
        self.inner, self.n, self.submitted = inner, n, 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        if self.submitted <= self.n:
            return self.inner.submit(fn, *args, **kwargs)
        future: cf.Future = cf.Future()
        future.set_exception(KeyboardInterrupt())
        return future


@pytest.fixture(scope="module")
def protocol(tmp_path_factory):
    path = tmp_path_factory.mktemp("proto") / "synthetic.toml"
    path.write_text(PROTOCOL)
    p = load_protocol(path)
    assert len(p.runs) == N_RUNS
    return p


@pytest.fixture(scope="module")
def reference(tmp_path_factory, protocol):
    """The uninterrupted sweep, one worker process."""
    out = tmp_path_factory.mktemp("ref") / "ref.mcap"
    result = run_sweep(protocol, out, workers=1, run_fn=synthetic_run, progress=False)
    assert result.executed == protocol.run_ids and result.reused == []
    return out.read_bytes()


def test_same_protocol_and_seed_give_the_same_bytes_with_two_workers(tmp_path, protocol, reference):
    out = tmp_path / "two.mcap"
    run_sweep(protocol, out, workers=2, run_fn=synthetic_run, progress=False)
    assert out.read_bytes() == reference
    assert not parts_dir(out).exists()


def test_any_executor_can_run_the_sweep(tmp_path, protocol, reference):
    with cf.ThreadPoolExecutor(max_workers=3) as pool:
        run_sweep(protocol, tmp_path / "threads.mcap", executor=pool, run_fn=synthetic_run, progress=False)
    run_sweep(protocol, tmp_path / "serial.mcap", executor=SerialExecutor(), run_fn=synthetic_run, progress=False)
    assert (tmp_path / "threads.mcap").read_bytes() == reference == (tmp_path / "serial.mcap").read_bytes()


def test_interrupted_then_resumed_equals_uninterrupted_and_plays_only_the_missing_runs(tmp_path, protocol, reference):
    out = tmp_path / "resumed.mcap"
    with cf.ProcessPoolExecutor(max_workers=2) as pool:
        with pytest.raises(KeyboardInterrupt):
            run_sweep(protocol, out, executor=InterruptAfter(pool, 2), run_fn=synthetic_run, progress=False)
    assert not out.exists()
    # The runs that were not yet started are cancelled; those that finished are kept.
    kept = sorted(int(p.stem) for p in parts_dir(out).glob("[0-9]*.mcap"))
    assert 1 <= len(kept) <= 2
    with pytest.raises(InputError, match="use --resume"):
        run_sweep(protocol, out, workers=2, run_fn=synthetic_run, progress=False)
    result = run_sweep(protocol, out, workers=2, resume=True, run_fn=synthetic_run, progress=False)
    assert result.reused == [protocol.run_ids[i] for i in kept]
    assert result.executed == [r for i, r in enumerate(protocol.run_ids) if i not in kept]
    assert len(result.executed) == N_RUNS - len(kept)
    assert out.read_bytes() == reference
    assert not parts_dir(out).exists()


def test_a_damaged_part_is_played_again_on_resume(tmp_path, protocol, reference):
    out = tmp_path / "damaged.mcap"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(protocol, out, executor=InterruptAfter(SerialExecutor(), 4), run_fn=synthetic_run, progress=False)
    part = parts_dir(out) / "00002.mcap"
    part.write_bytes(part.read_bytes()[:-100])
    result = run_sweep(protocol, out, executor=SerialExecutor(), resume=True, run_fn=synthetic_run, progress=False)
    assert result.executed == [protocol.run_ids[i] for i in (2, 4, 5)]
    assert out.read_bytes() == reference


def test_resume_refuses_parts_of_another_seed(tmp_path, protocol):
    out = tmp_path / "seed.mcap"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(protocol, out, executor=InterruptAfter(SerialExecutor(), 1), run_fn=synthetic_run, progress=False)
    with pytest.raises(InputError, match="another protocol, seed or software"):
        run_sweep(protocol.with_seed(12), out, executor=SerialExecutor(), resume=True, run_fn=synthetic_run, progress=False)


def test_resume_refuses_parts_of_another_viewer_rate_and_a_part_writes_the_sweeps_rate(tmp_path, protocol):
    out = tmp_path / "rate.mcap"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(protocol, out, executor=InterruptAfter(SerialExecutor(), 1), run_fn=synthetic_run, progress=False, viewer_rate="full")
    assert read_sweep(parts_dir(out) / "00000.mcap", channels=()).metadata["viewer_rate"] == "full"
    with pytest.raises(InputError, match="another protocol, seed or software version .or viewer rate."):
        run_sweep(protocol, out, executor=SerialExecutor(), resume=True, run_fn=synthetic_run, progress=False)
    result = run_sweep(protocol, out, executor=SerialExecutor(), resume=True, run_fn=synthetic_run, progress=False, viewer_rate="full")
    assert len(result.reused) == 1 and read_sweep(out, channels=()).metadata["viewer_rate"] == "full"


def test_a_failing_run_names_itself_and_keeps_the_others(tmp_path, protocol):
    out = tmp_path / "fail.mcap"
    with pytest.raises(InputError, match=r"run yaw-spin-0.3Hz-8dps: the yaw gimbal is jammed"):
        run_sweep(protocol, out, executor=SerialExecutor(), run_fn=failing_run, progress=False)
    assert not out.exists()
    assert (parts_dir(out) / "00000.mcap").exists()


def test_an_existing_output_is_replaced_only_with_force(tmp_path, protocol, reference):
    out = tmp_path / "old.mcap"
    out.write_bytes(b"precious")
    with pytest.raises(InputError, match="exists; use --force"):
        run_sweep(protocol, out, executor=SerialExecutor(), run_fn=synthetic_run, progress=False)
    assert out.read_bytes() == b"precious"
    run_sweep(protocol, out, executor=SerialExecutor(), force=True, run_fn=synthetic_run, progress=False)
    assert out.read_bytes() == reference


def test_runs_get_the_children_of_one_seed_sequence(reference, tmp_path, protocol):
    out = tmp_path / "r.mcap"
    out.write_bytes(reference)
    sweep = read_sweep(out, channels=())
    children = np.random.SeedSequence(11).spawn(N_RUNS)
    for i, run in enumerate(sweep.runs):
        seed = sweep.run_info[run.run_id]["seed"]
        assert seed["spawn_key"] == [i]
        assert seed["run_seed"] == int(children[i].generate_state(1, np.uint64)[0]) == run.summary["seed"]
    assert len({r.summary["seed"] for r in sweep.runs}) == N_RUNS
    assert run_seeds(11, N_RUNS) == [sweep.run_info[r]["seed"] for r in sweep.run_ids]
    assert sweep.metadata["protocol_digest"] == protocol.digest()
    assert sweep.metadata["run_function"] == f"{__name__}.synthetic_run"
    assert sweep.runs[0].summary["settings"] == protocol.settings() | {"components": None}


def test_each_run_is_measured_with_its_own_settings(tmp_path):
    # An ablation run (protocol [ablation] table) carries its own force components to the run.
    path = tmp_path / "ablation.toml"
    path.write_text(PROTOCOL + '\n[ablation]\ncomponents_off = ["wake"]\nsweeps = ["push"]\n')
    p = load_protocol(path)
    assert len(p.runs) == N_RUNS + 2
    run_sweep(p, tmp_path / "a.mcap", executor=SerialExecutor(), run_fn=synthetic_run, progress=False)
    sweep = read_sweep(tmp_path / "a.mcap", channels=())
    for planned, run in zip(p.runs, sweep.runs):
        assert run.run_id == planned.run_id
        assert run.summary["settings"]["components"] == (None if planned.components is None else list(planned.components))
    assert "wake" not in sweep.runs[-1].summary["settings"]["components"]


def test_progress_reports_runs_elapsed_and_eta(tmp_path, protocol):
    import io

    stream = io.StringIO()
    run_sweep(protocol, tmp_path / "p.mcap", executor=SerialExecutor(), run_fn=synthetic_run, stream=stream)
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("synthetic [") and "0/6 runs" in lines[0]
    assert "6/6 runs" in lines[-1] and "elapsed" in lines[-1] and "ETA 0:00" in lines[-1]


def test_default_output_is_named_after_protocol_and_seed(protocol):
    assert default_output(protocol) == Path("synthetic-seed11.mcap")
    assert default_output(protocol.with_seed(3), "/x") == Path("/x/synthetic-seed3.mcap")


# -- the real procedure -------------------------------------------------------------------


def test_ci_protocol_through_the_rig_and_the_cli(tmp_path):
    """`robowing sweep` on the reduced protocol: the real rig and sensor chain, in a subprocess
    from a fresh directory, with the default output name; the FCT opposes every rotation."""
    proc = subprocess.run(
        [sys.executable, "-m", "robowing", "sweep", "--protocol", "ci_reduced", "--workers", "2"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "ci_reduced-seed0.mcap"
    assert out.exists() and "30/30 runs" in proc.stderr
    sweep = read_sweep(out)
    assert sweep.run_ids == load_protocol("ci_reduced").run_ids
    for run in sweep.runs:
        axis = run.condition["axis"]
        assert run.run_id in proc.stdout
        if axis == "z":
            continue  # the vertical force is mostly the hover lift; its change is checked by the fits
        k = {"roll": 0, "pitch": 1, "yaw": 2, "x": 0, "y": 1}[axis]
        rotation = axis in ("roll", "pitch", "yaw")
        key = "torque_stroke_measured_mean_Nm" if rotation else "force_stroke_measured_mean_N"
        command = run.condition["omega_deg_s"] if rotation else run.condition["velocity_m_s"]
        # The stroke-averaged load opposes the rate or velocity (FCT, FCF are damping).
        assert np.sign(run.summary[key][k]) == -np.sign(command), run.run_id
        measured = run.channels["pair/torque_stroke_measured_Nm"]
        assert measured.dtype == np.float32 and measured.shape == (len(run.t_s), 3)
        assert {"right/oil/gauge_V", "left/air/wrench_sensor", "right/true/wake/wrench_stroke"} <= set(run.channels)
    assert "N·mm" in proc.stdout and "Traceback" not in proc.stderr
    again = subprocess.run(
        [sys.executable, "-m", "robowing", "sweep", "--protocol", "ci_reduced"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert again.returncode == 2 and again.stderr.count("\n") == 1 and "--force" in again.stderr


# -- one writer, own files, memory and disk on large protocols (issue 12) ------------------


def test_finishing_deletes_only_the_sweeps_own_files_in_the_parts_folder(tmp_path, protocol, reference):
    out = tmp_path / "own.mcap"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(protocol, out, executor=InterruptAfter(SerialExecutor(), 2), run_fn=synthetic_run, progress=False)
    note = parts_dir(out) / "notes.txt"
    note.write_text("mine")
    run_sweep(protocol, out, executor=SerialExecutor(), resume=True, run_fn=synthetic_run, progress=False)
    assert out.read_bytes() == reference
    assert sorted(p.name for p in parts_dir(out).iterdir()) == ["notes.txt"] and note.read_text() == "mine"
    # A folder left with only someone else's files is no unfinished sweep.
    run_sweep(protocol, tmp_path / "own.mcap", executor=SerialExecutor(), force=True, run_fn=synthetic_run, progress=False)
    assert note.read_text() == "mine"


def test_a_part_holds_its_run_not_the_whole_protocol(tmp_path):
    """Part files must not grow with the protocol (n parts x the whole protocol = n² on disk)."""
    protocols = []
    for repeats in (2, 20):  # the same run ids for run 0 (``-r1``), 12 or 120 runs
        path = tmp_path / f"r{repeats}.toml"
        path.write_text(PROTOCOL.replace("seed = 11", f"seed = 11\nrepeats = {repeats}"))
        protocols.append(load_protocol(path))
    assert [len(p.runs) for p in protocols] == [2 * N_RUNS, 20 * N_RUNS]
    sizes = []
    for p, name in zip(protocols, ("small", "big")):
        out = tmp_path / f"{name}.mcap"
        with pytest.raises(KeyboardInterrupt):
            run_sweep(p, out, executor=InterruptAfter(SerialExecutor(), 1), run_fn=synthetic_run, progress=False)
        part = parts_dir(out) / "00000.mcap"
        meta = read_sweep(part, channels=()).metadata
        assert "protocol" not in meta and meta["run_ids"] == [p.run_ids[0]]
        assert meta["part_of"]["protocol_digest"] == p.digest()
        sizes.append(part.stat().st_size)
    assert sizes[0] == sizes[1]


class _TrackingExecutor(cf.ThreadPoolExecutor):
    """Counts the futures still referenced (finished or not) each time one is submitted."""

    def __init__(self):
        import weakref

        super().__init__(max_workers=2)
        self.alive, self.most_alive = weakref.WeakSet(), 0

    def submit(self, fn, /, *args, **kwargs):
        future = super().submit(fn, *args, **kwargs)
        self.alive.add(future)
        self.most_alive = max(self.most_alive, len(self.alive))
        return future


def test_the_parent_drops_finished_runs_and_hands_out_a_bounded_number(tmp_path):
    path = tmp_path / "thirty.toml"
    path.write_text(PROTOCOL.replace("seed = 11", "seed = 11\nrepeats = 5"))
    p = load_protocol(path)
    with _TrackingExecutor() as pool:
        run_sweep(p, tmp_path / "t.mcap", executor=pool, run_fn=synthetic_run, progress=False, in_flight=3)
    # In flight, plus at most the one just finished whose pool thread has not yet let go of it:
    # bounded by in_flight, not by the 30 runs.
    assert len(p.runs) == 30 and pool.most_alive <= 3 + 2


def _wide_names(condition, settings):
    return ["run/measured", *(f"wide/{k}" for k in range(20000))]


def test_a_protocol_the_file_cannot_hold_is_refused_before_any_run(tmp_path, protocol, monkeypatch):
    def never(condition, run_id, seed, settings):  # pragma: no cover - must not be called
        raise AssertionError("a run was played")

    never.channel_names = _wide_names
    with pytest.raises(InputError, match=r"6 runs need .* more than the 65535 one sweep file can hold.* at most 3 runs"):
        run_sweep(protocol, tmp_path / "wide.mcap", executor=SerialExecutor(), run_fn=never, progress=False)
    assert not parts_dir(tmp_path / "wide.mcap").exists()
    # A run function that cannot list its channels is stopped at its first finished run (here
    # against a smaller limit: 6 synthetic runs of 13 channels: t_s, 6 arrays, 3 viewer copies, 3 means).
    from robowing.experiments import sweep as sweep_module

    monkeypatch.setattr(sweep_module, "MAX_CHANNEL_ID", 50)
    with pytest.raises(InputError, match=r"6 runs need 78 channels \(13 a run\), more than the 50"):
        run_sweep(protocol, tmp_path / "wide2.mcap", executor=SerialExecutor(), run_fn=synthetic_run, progress=False, in_flight=1)
    assert len(list(parts_dir(tmp_path / "wide2.mcap").glob("[0-9]*.mcap"))) == 1


def test_the_procedures_channel_count_is_what_the_writer_writes(tmp_path):
    """The capacity check's count for the real procedure equals the channels of a written run."""
    from mcap.reader import make_reader

    from robowing.experiments.log import run_channel_count, write_sweep
    from robowing.experiments.procedure import measure, record_channel_names

    p = load_protocol("ci_reduced")
    run = p.runs[0]
    rec = measure(run.condition, seed=1, **p.settings_for(run)).to_record(run.run_id)
    assert list(rec.channels) == record_channel_names(run.condition.fluid, p.settings_for(run)["components"])
    path = write_sweep(tmp_path / "one.mcap", [rec], {"protocol": "one"})
    with open(path, "rb") as f:
        n_written = len(make_reader(f).get_summary().channels)
    assert run_channel_count(record_channel_names(run.condition.fluid)) == n_written == 55  # 52 + the 3-D scene
    no_wake = tuple(c for c in ("translational", "rotational", "added_mass", "gravity", "buoyancy", "inertia"))
    rec2 = measure(run.condition, seed=1, components=no_wake).to_record(run.run_id)
    assert list(rec2.channels) == record_channel_names(run.condition.fluid, no_wake)


# -- the merge copies the parts; a full disk (issue 13, issue 12 class 1) --------------------

SYNTHETIC_CHANNELS = (
    "run/measured", "pair/torque_stroke_measured_Nm", "pair/torque_stroke_true_Nm", "pair/force_stroke_measured_N",
    "right/oil/gauge_V", "right/oil/overload",
)  # fmt: skip


def listed_run(condition, run_id, seed, settings) -> RunRecord:
    """:func:`synthetic_run` with its channels listed beforehand: its parts carry their final
    channel ids and the merge copies them."""
    return synthetic_run(condition, run_id, seed, settings)


listed_run.channel_names = lambda condition, settings: list(SYNTHETIC_CHANNELS)


@pytest.fixture(scope="module")
def listed_reference(tmp_path_factory, protocol):
    out = tmp_path_factory.mktemp("listed") / "listed.mcap"
    run_sweep(protocol, out, executor=SerialExecutor(), run_fn=listed_run, progress=False)
    return out.read_bytes()


def test_the_merge_copies_the_parts_into_the_file_the_writer_would_write(tmp_path, protocol, listed_reference):
    """The merged file equals the original records encoded in one writer with the same channel
    ids (nothing decoded and encoded again), with one or two workers; the mcap package's
    indexed reader finds every message through the summary's recomputed offsets."""
    from mcap.reader import make_reader

    from robowing.experiments import sweep as sweep_module
    from robowing.experiments.log import SweepWriter

    out = tmp_path / "two.mcap"
    run_sweep(protocol, out, workers=2, run_fn=listed_run, progress=False)
    assert out.read_bytes() == listed_reference
    ranges = sweep_module.channel_ranges(protocol, listed_run)
    assert ranges[1][0] - ranges[0][0] == 14  # t_s, 6 arrays, 3 viewer copies, 4 means at most (3 here)
    seeds = run_seeds(protocol.seed, N_RUNS)
    direct = tmp_path / "direct.mcap"
    with open(direct, "wb") as f:
        writer = SweepWriter(f, sweep_module._metadata(protocol, listed_run))
        for run in protocol.runs:
            rec = listed_run(run.condition, run.run_id, seeds[run.index]["run_seed"], protocol.settings_for(run))
            writer.add_run(rec, index=run.index, seed=seeds[run.index], first_channel_id=ranges[run.index][0])
        writer.finish()
    assert direct.read_bytes() == listed_reference
    with open(out, "rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        n = sum(1 for _ in reader.iter_messages())
    assert n == stats.message_count > 0 and stats.channel_count == 13 * N_RUNS
    assert read_sweep(out).run_ids == protocol.run_ids


def test_a_part_without_its_final_channel_ids_is_encoded_again_to_the_same_bytes(tmp_path, protocol, listed_reference):
    """A kept part encoded with ids from 1 (as an older version did) is decoded and encoded
    again at the merge, with its float64 channels as the run gave them: the same bytes."""
    from robowing.experiments.log import SweepWriter

    out = tmp_path / "old.mcap"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(protocol, out, executor=InterruptAfter(SerialExecutor(), 3), run_fn=listed_run, progress=False)
    part = parts_dir(out) / "00002.mcap"
    old = read_sweep(part)
    seeds = run_seeds(protocol.seed, N_RUNS)
    run = protocol.runs[2]
    rec = listed_run(run.condition, run.run_id, seeds[2]["run_seed"], protocol.settings_for(run))
    with open(part, "wb") as f:
        writer = SweepWriter(f, old.metadata)
        writer.add_run(rec, index=2, seed=seeds[2])
        writer.finish()
    assert read_sweep(part).run_ids == [run.run_id]
    result = run_sweep(protocol, out, executor=SerialExecutor(), resume=True, run_fn=listed_run, progress=False)
    assert run.run_id in result.reused
    assert out.read_bytes() == listed_reference


class _FullDisk:
    """``open`` for a disk with ``room`` bytes left: the write that passes it gets what fits,
    then ENOSPC, as a disk that fills while writing."""

    def __init__(self, room: int):
        self.room = room

    def open(self, path, mode="r", *args, **kwargs):
        f = open(path, mode, *args, **kwargs)
        return _Filling(f, self) if "w" in mode else f


class _Filling:
    def __init__(self, f, disk: _FullDisk):
        self._f, self._disk = f, disk

    def write(self, data):
        n = len(data)
        if n > self._disk.room:
            self._f.write(bytes(memoryview(data)[: self._disk.room]))
            self._disk.room = 0
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._disk.room -= n
        return self._f.write(data)

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()


@pytest.mark.parametrize("fill", [0.3, 1.2, 1.97], ids=["early", "midway", "at the merge's end"])
def test_a_full_disk_is_one_line_removes_the_partial_file_and_keeps_the_finished_parts(tmp_path, protocol, listed_reference, fill, monkeypatch):
    """The parts and the merged file (built as they arrive) together take about twice the
    file: a disk that fills early, midway or at the merge's end gives one line naming the
    cause and the runs kept, and no partial file; --resume finishes it to the same bytes."""
    from robowing.experiments import sweep as sweep_module
    from robowing.experiments.output_files import OutputError

    out = tmp_path / "full.mcap"
    monkeypatch.setattr(sweep_module, "open", _FullDisk(int(fill * len(listed_reference))).open, raising=False)
    with pytest.raises(OutputError) as exc:
        run_sweep(protocol, out, executor=SerialExecutor(), run_fn=listed_run, progress=False)
    monkeypatch.undo()
    names = sorted(p.name for p in parts_dir(out).iterdir())
    kept = len(names) - 1
    assert names == [*(f"{i:05d}.mcap" for i in range(kept)), "manifest.json"]  # no temporary file, no merged file
    msg = str(exc.value)
    assert "\n" not in msg and "No space left on device" in msg and f"{kept} of {N_RUNS} runs kept" in msg and "--resume" in msg
    assert not out.exists()
    result = run_sweep(protocol, out, executor=SerialExecutor(), resume=True, run_fn=listed_run, progress=False)
    assert result.reused == protocol.run_ids[:kept]
    assert out.read_bytes() == listed_reference


def test_robowing_sweep_on_a_full_disk_exits_2_with_one_line(tmp_path, capsys, monkeypatch):
    from robowing.cli import main
    from robowing.experiments import sweep as sweep_module

    path = tmp_path / "one.toml"
    path.write_text(protocol_toml("one", 1, '[[sweep]]\nname = "s"\naxes = ["roll"]\nfreq_hz = 0.4\nomega_deg_s = 8.0\n', sample_rate_hz=40.0, noise=False))
    monkeypatch.setattr(sweep_module, "open", _FullDisk(200).open, raising=False)  # the manifest, not the merged file's start
    code = main(["sweep", "--protocol", str(path), "--out", str(tmp_path / "one.mcap"), "--workers", "1", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "No space left on device" in err and "internal error" not in err, err
    assert "0 of 1 runs kept" in err and not (tmp_path / "one.mcap").exists()
