"""The sweep runner: every run of a protocol, in parallel, resumable, into one MCAP file.

``run_sweep(protocol, out)``:

1. Seeds. ``numpy.random.SeedSequence(protocol.seed).spawn(n_runs)`` gives run ``i`` its own
   child; the measurement's integer seed is the child's first 64-bit state word. A run's
   numbers depend on its condition and its position in the protocol only.
2. Runs go through the ``concurrent.futures.Executor`` interface: by default a
   ``ProcessPoolExecutor`` (``fork`` start on Linux), but any executor
   can be passed in — Dask's ``Client.get_executor()`` included, since workers return the
   encoded run as bytes and never touch the file system. A worker plays the run
   (``run_fn``, default :func:`measure_run`) and encodes it as a one-run sweep file.
3. Nothing lost. The parent writes each finished run as a part file
   (``<out>.parts/<index>.mcap``, atomically) as soon as it arrives. A crash or Ctrl-C keeps
   them; ``resume=True`` checks them (CRC), keeps the good ones and runs only what is missing.
4. The merged file is built while the runs play: each part is appended, in protocol order,
   to a temporary file beside them as soon as it and every earlier part are there; a worker
   encodes its run with the channel ids it has in the merged file (:func:`channel_ranges`),
   so the parts' compressed chunks are copied, never decoded and compressed again. When the
   last is in, the file is fsynced and renamed onto ``out``; then the parts go. The merged file
   is a function of the protocol, the seed and the software only: the same bytes with 1 or N
   workers, in whatever order the runs finish, interrupted and resumed or not. A full disk is
   one line (:class:`~robowing.experiments.output_files.OutputError`); the finished parts stay.

An existing ``out`` is never replaced without ``force=True``.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import hashlib
import io
import json
import multiprocessing
import os
import re
import signal
import stat
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import threadpoolctl

from robowing.experiments.condition import RunCondition
from robowing.experiments.log.display import check_viewer_rate
from robowing.experiments.log import FORMAT, MAX_CHANNEL_ID, LogError, PartMismatch, SweepWriter, as_recorded, read_sweep, run_channel_count, software_versions, to_json
from robowing.experiments.output_files import OutputError, atomic_output, check_parts_dir, make_parts_dir, open_part, parts_dir, remove_own_files
from robowing.experiments.output_lock import output_lock
from robowing.experiments.procedure import measure, record_channel_names
from robowing.experiments.progress import ProgressLine, clock
from robowing.experiments.protocol import Protocol
from robowing.experiments.record import RunRecord
from robowing.experiments.termination import interrupt_pending
from robowing.kinematics.config import InputError
from robowing.rig.allocator import tune_allocator

__all__ = ["SweepFailed", "RunFunction", "measure_run", "run_seeds", "default_output", "parts_dir", "kept_runs", "check_capacity", "run_sweep", "SweepResult", "SerialExecutor"]

#: ``run_fn(condition, run_id, seed, settings) -> RunRecord``; ``settings`` are the run's
#: measurement keywords (:meth:`Protocol.settings_for`). Must be picklable (a module-level function).
#: An optional attribute ``run_fn.channel_names(condition, settings)`` lists the record's
#: channels without playing the run, so that :func:`check_capacity` can refuse a protocol
#: before any work; without it the check waits for the first finished run.
RunFunction = Callable[[RunCondition, str, int, Mapping[str, Any]], RunRecord]

_MANIFEST = "manifest.json"
_MERGED = "merged.mcap.tmp"
#: Every file name the sweep writes into ``<out>.parts/``: the only ones it ever deletes.
_OWN_FILES = re.compile(r"(\d{5,}\.mcap|manifest\.json|merged\.mcap\.tmp|\.(\d{5,}\.mcap|manifest\.json)(\.[a-z0-9_]{8})?\.tmp)")


def measure_run(condition: RunCondition, run_id: str, seed: int, settings: Mapping[str, Any]) -> RunRecord:
    """The rig's procedure for one run (``experiments.procedure.measure``), as a log record."""
    return measure(condition, seed=seed, **settings).to_record(run_id)


def _measure_run_channels(condition: RunCondition, settings: Mapping[str, Any]) -> list[str]:
    return record_channel_names(condition.fluid, settings.get("components"), settings.get("aero"))


measure_run.channel_names = _measure_run_channels


def run_seeds(seed: int, n_runs: int) -> list[dict[str, Any]]:
    """Per-run seed records: the sweep seed, the child's spawn key and the integer run seed."""
    children = np.random.SeedSequence(seed).spawn(n_runs)
    return [
        {"sweep_seed": int(seed), "spawn_key": [int(k) for k in c.spawn_key], "run_seed": int(c.generate_state(1, np.uint64)[0])}
        for c in children
    ]


def default_output(protocol: Protocol, directory: str | os.PathLike = ".") -> Path:
    """``<directory>/<protocol>-seed<seed>.mcap``."""
    return Path(directory) / f"{protocol.name}-seed{protocol.seed}.mcap"


class SerialExecutor(cf.Executor):
    """Runs each task in the calling process when it is submitted (debugging, profiling)."""

    def submit(self, fn, /, *args, **kwargs):
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed to the caller through the future, like a pool
            future.set_exception(exc)
        return future


@dataclass
class SweepResult:
    """What a call did: the file, the runs computed now and those taken from earlier parts."""

    path: Path
    n_runs: int
    executed: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0
    #: ``resume`` found ``out`` already finished (this protocol, seed and software): nothing run.
    already_complete: bool = False


class SweepFailed(RuntimeError):
    """The sweep stopped for a reason other than bad input (a worker process killed); the
    finished runs are kept in the parts folder. Its message is one line."""


@dataclass(frozen=True)
class _Task:
    index: int
    run_id: str
    condition: RunCondition
    seed: dict
    settings: dict
    #: The run's channel ids in the merged file, [first, end) (None: not known beforehand).
    channel_ids: tuple[int, int] | None = None


def _execute(run_fn: RunFunction, task: _Task, metadata: Mapping[str, Any]) -> tuple[int, bytes]:
    """In a worker: play one run and encode it as a one-run sweep file (bytes) with the part
    metadata ``metadata``."""
    global _playing
    if _terminating is not None:  # SIGTERM came while this worker was between runs
        os._exit(_terminating)
    _playing = True
    try:
        try:
            record = run_fn(task.condition, task.run_id, task.seed["run_seed"], task.settings)
        except InputError as exc:
            raise InputError(f"run {task.run_id}: {exc}") from None
        if not isinstance(record, RunRecord) or record.run_id != task.run_id:
            raise RuntimeError(f"run {task.run_id}: the run function returned {type(record).__name__} {getattr(record, 'run_id', '')!r}")
        buf = io.BytesIO()
        writer = SweepWriter(buf, metadata)
        first, end = task.channel_ids or (None, None)
        writer.add_run(record, index=task.index, seed=task.seed, first_channel_id=first)
        if end is not None and writer.last_channel_id >= end:
            raise RuntimeError(f"run {task.run_id}: more channels than the run function's channel_names lists ({end - first})")
        writer.finish()
        return task.index, buf.getvalue()
    finally:
        _playing = False


#: In a worker: True while it plays a run (:func:`_execute`); False while it waits for one or
#: the pool sends its result back.
_playing = False
#: In a worker: the exit status SIGTERM asked for (None: none came).
_terminating: int | None = None
#: [s] how long a worker that gets SIGTERM between runs lives on: long enough to finish
#: sending a result to the parent (a few MB through a pipe the parent reads at once).
SEND_GRACE_S = 1.0


def _worker_sigterm(signum, frame) -> None:
    """In a worker: SIGTERM ends it — at once while it plays a run (the pool sees a worker gone
    and fails the run), a moment later otherwise. Between runs a result may be on its way to
    the parent, and a worker that dies in the middle of writing it leaves the parent's pool
    reading a message that never ends: 5 of 20 sweeps sent SIGTERM to their whole process group
    (systemd, ``timeout``) hung. It does not start another run meanwhile."""
    global _terminating
    status = 128 + signum
    if _playing:
        os._exit(status)
    _terminating = status
    timer = threading.Timer(SEND_GRACE_S, os._exit, args=(status,))
    timer.daemon = True
    timer.start()


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _worker_init(parent_pid: int) -> None:
    """In each worker of the default pool: leave Ctrl-C to the parent (a terminal sends it to the
    whole process group; the parent stops handing out runs and keeps the finished ones), and
    never outlive the parent, however it dies. On Linux the kernel kills the worker when its
    parent exits (``PR_SET_PDEATHSIG``); elsewhere a thread polls the parent's PID.

    SIGTERM ends the worker (:func:`_worker_sigterm`, never mid-way through sending a result): a
    forked worker would otherwise inherit the parent's ``termination.sigterm_as_interrupt``
    handler, and the pool itself stops the workers of a broken pool with SIGTERM and then waits
    for them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_sigterm)
    # One BLAS thread per worker (a forked worker inherits the parent's limit; a spawned one
    # does not): see run_sweep.
    threadpoolctl.threadpool_limits(1)
    # The rig's freed arrays reused instead of page-faulted in afresh (rig.allocator).
    tune_allocator()
    armed = False
    if sys.platform.startswith("linux"):
        try:
            armed = ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent_pid:  # the parent died before the death signal was armed
        os._exit(1)
    if not armed:
        threading.Thread(target=_watch_parent, args=(parent_pid,), name="robowing-parent-watch", daemon=True).start()


def _watch_parent(parent_pid: int, interval_s: float = 0.5) -> None:
    while os.getppid() == parent_pid:
        time.sleep(interval_s)
    os._exit(1)


def _pool_context():
    """``fork`` where it is safe (Linux): workers start at once with every module loaded, and
    scripts calling :func:`run_sweep` need no ``if __name__ == "__main__"`` guard. Elsewhere
    (macOS, Windows) the platform's default, which needs that guard."""
    if sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context()


def _write_atomic(path: Path, data: bytes) -> None:
    """``data`` into ``path`` through :func:`~robowing.experiments.output_files.atomic_output`:
    a full disk is one :class:`OutputError` line and no partial file."""
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


def _part_path(parts: Path, index: int) -> Path:
    return parts / f"{index:05d}.mcap"


def _metadata(protocol: Protocol, run_fn: RunFunction, viewer_rate: str | float = "auto") -> dict[str, Any]:
    """The merged file's ``robowing.sweep`` record (a plain dict: add keys, never rename)."""
    return {
        "viewer_rate": viewer_rate,
        "protocol": protocol.as_dict(),
        "protocol_toml": protocol.text,
        "protocol_digest": protocol.digest(),
        "parameters": protocol.parameters(),
        "seed": protocol.seed,
        "run_ids": protocol.run_ids,
        "run_function": f"{run_fn.__module__}.{getattr(run_fn, '__qualname__', type(run_fn).__qualname__)}",
        "time_base": "per-run topics /<run_id>/...; log_time = publish_time = simulated time since the wing started from rest [ns]",
        "software": software_versions(),
    }


def _digest(metadata: Mapping[str, Any]) -> str:
    return hashlib.sha256(to_json(metadata).encode()).hexdigest()


def _part_metadata(metadata: Mapping[str, Any], digest: str, run_id: str) -> dict[str, Any]:
    """A part file's ``robowing.sweep`` record: which sweep it belongs to, not the whole
    protocol (which would make the parts of an n-run sweep weigh n² on disk). The merge writes
    the full record once."""
    return {
        "part_of": {"sweep_digest": digest, "protocol": metadata["protocol"]["name"], "protocol_digest": metadata["protocol_digest"]},
        "run_ids": [run_id],
        "run_function": metadata["run_function"],
        "software": metadata["software"],
        "viewer_rate": metadata.get("viewer_rate", "auto"),
    }


def _good_part(path: Path, run_id: str, digest: str) -> bool:
    """A part that reads back whole (every CRC), belongs to this sweep and holds the expected run."""
    try:
        sweep = read_sweep(path, channels=())
    except LogError:
        return False
    return sweep.run_ids == [run_id] and (sweep.metadata.get("part_of") or {}).get("sweep_digest") == digest


def _channel_counts(protocol: Protocol, run_fn: RunFunction) -> list[int] | None:
    """The most channels each run can take in the file (``run_fn.channel_names``, see
    :data:`RunFunction`), in protocol order; None for a run function without it."""
    names_of = getattr(run_fn, "channel_names", None)
    if names_of is None:
        return None
    counts: dict[tuple, int] = {}  # runs that share fluid and components share their channel list
    out = []
    for run in protocol.runs:
        settings = protocol.settings_for(run)
        key = (run.condition.fluid, to_json(settings.get("components")))
        if key not in counts:
            counts[key] = run_channel_count(names_of(run.condition, settings))
        out.append(counts[key])
    return out


def channel_ranges(protocol: Protocol, run_fn: RunFunction = measure_run) -> list[tuple[int, int]] | None:
    """Each run's channel ids in the merged file, ``[first, end)`` in protocol order: run *i*
    starts after the most channels runs 0..i-1 can take. A worker encodes its part with these
    ids, so the merge copies its compressed chunks instead of decoding and compressing them
    again. None for a run function without ``channel_names`` (its parts are re-encoded)."""
    counts = _channel_counts(protocol, run_fn)
    if counts is None:
        return None
    ends = np.cumsum(counts, dtype=np.int64) + 1
    return [(int(e - c), int(e)) for c, e in zip(counts, ends)]


def check_capacity(protocol: Protocol, run_fn: RunFunction = measure_run) -> None:
    """Refuse a protocol whose runs need more channels than one sweep file holds
    (:data:`MAX_CHANNEL_ID`: MCAP channel ids are 16-bit), before any run is played.

    Uses ``run_fn.channel_names`` (see :data:`RunFunction`); a run function without it is
    checked on its first finished run instead.
    """
    counts = _channel_counts(protocol, run_fn)
    if counts is not None:
        _refuse_over_capacity(protocol, sum(counts), max(counts, default=1))


def _refuse_over_capacity(protocol: Protocol, total: int, per_run: int) -> None:
    if total > MAX_CHANNEL_ID:
        most = MAX_CHANNEL_ID // per_run
        raise InputError(
            f"protocol {protocol.name}: {len(protocol.runs)} runs need {total} channels ({per_run} a run), more than the "
            f"{MAX_CHANNEL_ID} one sweep file can hold (MCAP channel ids are 16-bit); split it into protocol files of at most "
            f"{most} runs (e.g. one per [[sweep]] table, or fewer repeats)"
        )


class _Progress(ProgressLine):
    """Runs done, elapsed and ETA on stderr (``experiments.progress``), with a bar."""

    def __init__(self, total: int, done: int, label: str, enabled: bool, stream=None):
        super().__init__(total, done, enabled, stream)
        self.label = label
        self.draw()

    def draw(self, final: bool = False) -> None:
        if not self.enabled:
            return
        width = 24
        fill = int(width * self.done / self.total) if self.total else width
        bar = "#" * fill + "." * (width - fill)
        self.show(f"{self.label} [{bar}] {self.done}/{self.total} runs  elapsed {clock(self.elapsed_s())}  ETA {self.eta()}", final)

    def advance(self) -> None:
        self.done += 1
        self.draw(final=self.done == self.total)


def _refuse_odd(path: Path) -> None:
    """One line for a symbolic link, a directory or a device in the name of a file of ours
    (never followed, never deleted)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(st.st_mode):
        raise OutputError(f"{path}: a symbolic link in the name of a part; refusing to follow it (remove it)")
    if not stat.S_ISREG(st.st_mode):
        what = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise OutputError(f"{path}: {what} in the name of a part; remove it")


def _prepare_parts(parts: Path, digest: str, resume: bool, force: bool) -> None:
    manifest = parts / _MANIFEST
    exists = check_parts_dir(parts)
    if exists:
        _refuse_odd(manifest)
    if exists and manifest.exists():
        if force:
            remove_own_files(parts, _OWN_FILES)
        elif not resume:
            raise InputError(f"{parts}: the parts of an unfinished sweep are there; use --resume to finish it or --force to start over")
        else:
            try:
                with open_part(manifest, "sweep manifest") as f:
                    same = json.loads(f.read(2**20).decode("utf-8"))["digest"] == digest
            except (OSError, ValueError, KeyError, TypeError):
                same = False
            if not same:
                raise InputError(
                    f"{parts}: these parts belong to another protocol, seed or software version (or viewer rate); use --force to start over"
                )
            return
    elif force:
        remove_own_files(parts, _OWN_FILES)  # parts of a sweep that had not written its manifest yet
    make_parts_dir(parts)
    _write_atomic(manifest, json.dumps({"format": FORMAT, "digest": digest}, sort_keys=True).encode())


class _Merge:
    """The merged file, built while the runs play: the parts in protocol order into
    ``<parts>/merged.mcap.tmp``, each as soon as it and every earlier part are on disk
    (:meth:`advance`), so that writing the file overlaps the runs; :meth:`finish` fsyncs it and
    renames it onto ``out``, then the sweep's own files in ``parts`` go; :meth:`discard`
    removes it (an interruption, a failure: the parts stay).

    With ``ranges`` (:func:`channel_ranges`) each part's records are copied as they are
    (:meth:`SweepWriter.copy_run`); a part encoded without them (kept from an older version)
    and every part of a run function without ``channel_names`` is decoded and encoded again.
    Both give the same bytes, in whatever order the parts arrive. A full disk is one
    :class:`OutputError` line."""

    def __init__(self, parts: Path, out: Path, n_runs: int, metadata: Mapping[str, Any], ranges: list[tuple[int, int]] | None):
        self.parts, self.out, self.n_runs, self.ranges = parts, out, n_runs, ranges
        self.tmp = parts / _MERGED
        self.next = 0
        self._f = None
        with self._writing():
            self._f = open(self.tmp, "wb")
            self._writer = SweepWriter(self._f, metadata)

    @contextlib.contextmanager
    def _writing(self):
        try:
            yield
        except OSError as exc:  # a full disk, an I/O error: one line, the parts stay
            self.discard()
            raise OutputError(f"{self.out}: cannot write ({exc.strerror or type(exc).__name__}); nothing written") from None

    def advance(self) -> None:
        """Copy every part from the next one on that is on disk, in protocol order."""
        with self._writing():
            while self.next < self.n_runs and _part_path(self.parts, self.next).exists():
                self._add(self.next)
                self.next += 1

    def _add(self, i: int) -> None:
        part = _part_path(self.parts, i)
        if self.ranges is not None:
            data = part.read_bytes()
            try:
                self._writer.copy_run(data)
                return
            except PartMismatch:
                pass
            finally:
                del data  # one run in memory at a time
        sweep = read_sweep(part)
        record, info = sweep.runs[0], sweep.run_info[sweep.run_ids[0]]
        first = None if self.ranges is None else self.ranges[i][0]
        self._writer.add_run(as_recorded(record, info), index=i, seed=info["seed"], first_channel_id=first)

    def finish(self, force: bool) -> None:
        self.advance()
        if self.next != self.n_runs:
            raise RuntimeError(f"merge: part {self.next} of {self.n_runs} is missing")
        with self._writing():
            self._writer.finish()
            self._f.flush()
            os.fsync(self._f.fileno())
            self._f.close()
        self._f = None
        if self.out.exists() and not force:  # the lock keeps robowing out; something else wrote it
            self.tmp = None  # kept for the user
            raise InputError(f"{self.out}: appeared while the sweep ran; the merged file is kept at {self.parts / _MERGED} (use --force to replace)")
        with self._writing():
            os.replace(self.tmp, self.out)
        remove_own_files(self.parts, _OWN_FILES)

    def discard(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
        if self.tmp is not None:
            self.tmp.unlink(missing_ok=True)


def run_sweep(
    protocol: Protocol,
    out: str | os.PathLike | None = None,
    *,
    workers: int | None = None,
    executor: cf.Executor | None = None,
    resume: bool = False,
    force: bool = False,
    run_fn: RunFunction = measure_run,
    progress: bool = True,
    stream=None,
    in_flight: int | None = None,
    viewer_rate: str | float = "auto",
) -> SweepResult:
    """Run every run of ``protocol`` and write them to ``out`` (default :func:`default_output`).

    ``workers``: processes of the default executor (default: the CPU count); ``executor``:
    any ``concurrent.futures.Executor`` instead (not shut down here). ``resume``: keep the
    parts of an interrupted sweep and run only the missing runs. ``force``: replace an
    existing output and discard old parts (not with ``resume``). ``progress``: the progress
    line on ``stream`` (default stderr). ``in_flight``: runs handed to the executor at a time
    (default: twice the workers; with an ``executor`` of unknown size, twice the CPU count):
    finished runs go to disk and are dropped, so the parent's memory does not grow with the
    protocol. ``viewer_rate``: the viewer copies' (``/<run>/plot/...``) rate,
    ``experiments.log.display``: ``"auto"`` (100 samples a stroke and every sample a plot's
    line needs), ``"full"`` (every sample) or a rate in Hz; the array channels keep every sample.

    The whole call holds the lock on ``out`` (:func:`output_lock`): a second sweep or resume of
    the same output is refused with one line naming the holder.
    """
    t0 = time.perf_counter()
    out = Path(out) if out is not None else default_output(protocol)
    if resume and force:
        raise InputError("--resume and --force together: --resume finishes the kept parts, --force discards them; choose one")
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers or not 1 <= workers <= 256):
        raise InputError(f"workers = {workers!r}: allowed range is [1, 256]")
    if in_flight is not None and (isinstance(in_flight, bool) or int(in_flight) != in_flight or in_flight < 1):
        raise InputError(f"in_flight = {in_flight!r}: must be a whole number >= 1")
    if not out.parent.is_dir():
        raise InputError(f"{out}: no directory {out.parent}")
    check_capacity(protocol, run_fn)
    viewer_rate = check_viewer_rate(viewer_rate)
    # One BLAS thread in this process and in the workers it forks (restored on return): the
    # pool fills the cores, and OpenBLAS threads (one per core, numpy's and scipy's) would
    # spin against the workers (~1.5 s of the default sweep's 5 s on 2 cores).
    with output_lock(out), threadpoolctl.threadpool_limits(1):
        if out.exists() and not force:
            if resume:
                return _finished(protocol, out, run_fn, t0, viewer_rate)
            raise InputError(f"{out}: exists; use --force to replace it")
        return _locked_sweep(protocol, out, t0, workers, executor, resume, force, run_fn, progress, stream, in_flight, viewer_rate)


def _finished(protocol: Protocol, out: Path, run_fn: RunFunction, t0: float, viewer_rate: str | float = "auto") -> SweepResult:
    """``resume`` on an existing ``out``: nothing to do if it is this sweep, whole (every CRC);
    one line naming what it is otherwise."""
    try:
        sweep = read_sweep(out, channels=())
    except LogError as exc:
        raise InputError(f"{exc}; use --force to run the sweep again") from None
    ours = json.loads(to_json(_metadata(protocol, run_fn, viewer_rate)))  # as the file stores it (lists, not tuples)
    if to_json({k: sweep.metadata.get(k) for k in ours}) != to_json(ours):
        raise InputError(f"{out}: exists and holds another protocol, seed or software version (or viewer rate); use --force to replace it, or choose another --out")
    return SweepResult(path=out, n_runs=len(protocol.runs), reused=list(sweep.run_ids), elapsed_s=time.perf_counter() - t0, already_complete=True)


def _locked_sweep(protocol, out, t0, workers, executor, resume, force, run_fn, progress, stream, in_flight, viewer_rate="auto") -> SweepResult:
    metadata = _metadata(protocol, run_fn, viewer_rate)
    digest = _digest(metadata)
    parts = parts_dir(out)
    _prepare_parts(parts, digest, resume, force)

    seeds = run_seeds(protocol.seed, len(protocol.runs))
    ranges = channel_ranges(protocol, run_fn)
    result = SweepResult(path=out, n_runs=len(protocol.runs))
    todo = []
    for run in protocol.runs:
        part = _part_path(parts, run.index)
        _refuse_odd(part)
        if part.exists() and _good_part(part, run.run_id, digest):
            result.reused.append(run.run_id)
        else:
            part.unlink(missing_ok=True)
            ids = None if ranges is None else ranges[run.index]
            todo.append(_Task(run.index, run.run_id, run.condition, seeds[run.index], protocol.settings_for(run), ids))

    bar = _Progress(result.n_runs, len(result.reused), protocol.name, progress, stream)
    try:
        merge = _Merge(parts, out, result.n_runs, metadata, ranges)
        try:
            merge.advance()  # the parts kept from before
            if todo:
                _play(executor, workers, in_flight, run_fn, todo, metadata, digest, parts, result, bar, protocol, merge)
            merge.finish(force)
        except BaseException:
            merge.discard()
            raise
    except OutputError as exc:
        raise _kept(exc, parts, result.n_runs) from None
    except cf.process.BrokenProcessPool:  # a worker killed (the OOM killer, SIGKILL): not a bug
        raise SweepFailed(
            f"a worker process died (killed by a signal, perhaps for lack of memory); {kept_runs(parts)} of {result.n_runs} runs "
            f"kept in {parts}: run again with --resume (fewer --workers if memory is short)"
        ) from None
    result.elapsed_s = time.perf_counter() - t0
    return result


def _play(executor, workers, in_flight, run_fn, todo, metadata, digest, parts, result, bar, protocol, merge) -> None:
    """:func:`_run_tasks` on ``executor``, or on a process pool of ``workers`` made and shut down here."""
    own = executor is None
    if own:
        pool_size = min(len(todo), workers or os.cpu_count() or 1)
        executor = cf.ProcessPoolExecutor(max_workers=pool_size, mp_context=_pool_context(), initializer=_worker_init, initargs=(os.getpid(),))
        in_flight = in_flight or 2 * pool_size
    else:
        in_flight = in_flight or 2 * (getattr(executor, "_max_workers", None) or os.cpu_count() or 1)
    try:
        _run_tasks(executor, run_fn, todo, metadata, digest, parts, result, bar, protocol, in_flight, merge)
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)


def kept_runs(parts: Path) -> int:
    """How many finished runs ``parts`` (:func:`parts_dir`) holds: its part files."""
    return sum(1 for p in parts.glob("[0-9]*.mcap") if re.fullmatch(r"\d{5,}\.mcap", p.name)) if parts.is_dir() else 0


def _kept(exc: OutputError, parts: Path, n_runs: int) -> OutputError:
    """``exc``'s line, with the runs kept in ``parts`` and how to finish."""
    return OutputError(f"{exc}; {kept_runs(parts)} of {n_runs} runs kept in {parts}: make room and run again with --resume")


def _run_tasks(executor, run_fn, todo, metadata, digest, parts, result, bar, protocol, in_flight, merge: _Merge) -> None:
    """Hand out ``todo`` in protocol order, at most ``in_flight`` at a time; store each finished
    run as a part and drop it. On a failure or Ctrl-C (or SIGTERM, as
    :class:`~robowing.experiments.termination.Terminated`) stop handing out runs, keep those that
    finish, then re-raise; a second interrupt stops waiting for them."""
    queue = iter(todo)
    running: dict[cf.Future, _Task] = {}
    finished: list[str] = []
    failure: BaseException | None = None
    checked_capacity = getattr(run_fn, "channel_names", None) is not None

    def top_up() -> None:
        while failure is None and len(running) < in_flight:
            task = next(queue, None)
            if task is None:
                return
            running[executor.submit(_execute, run_fn, task, _part_metadata(metadata, digest, task.run_id))] = task

    top_up()
    while running:
        pending = interrupt_pending() if failure is None else None
        if pending is not None:
            # A SIGTERM or Ctrl-C whose exception was lost where it landed (a __del__): as if it
            # got through.
            failure = pending
            for f in running:
                f.cancel()
        try:
            done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
        except KeyboardInterrupt as exc:
            if isinstance(failure, KeyboardInterrupt):
                raise  # a second interrupt: stop waiting for the runs in flight
            failure = exc
            for f in running:
                f.cancel()
            continue
        for fut in sorted(done, key=lambda f: running[f].index):  # the first failure in protocol order
            task = running.pop(fut)
            if fut.cancelled():
                continue
            exc = fut.exception()
            if exc is not None:
                if failure is None:
                    failure = exc
                    for f in running:
                        f.cancel()
                continue
            index, data = fut.result()
            part = _part_path(parts, index)
            _write_atomic(part, data)
            del data
            finished.append(task)
            bar.advance()
            merge.advance()
            if not checked_capacity:  # a run function that cannot list its channels beforehand
                checked_capacity = True
                n_channels = len(read_sweep(part, channels=()).run_info[task.run_id]["channels"])  # t_s and viewer copies included
                try:
                    _refuse_over_capacity(protocol, n_channels * len(protocol.runs), n_channels)
                except InputError as err:
                    failure = failure or err
                    for f in running:
                        f.cancel()
        del done, fut  # hold no finished run while handing out the next
        top_up()
    result.executed = [t.run_id for t in sorted(finished, key=lambda t: t.index)]
    if failure is not None:
        bar.close()
        raise failure
