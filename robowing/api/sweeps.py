"""``robowing.sweep`` and ``robowing.read_sweep``: a protocol's runs into one MCAP file, and back.

The same operation as ``robowing sweep``: the protocol (a name in ``data/protocols`` or a path)
is validated, its runs played in parallel through the rig and the sensor and logged to one MCAP
file (docs/log_format.md) by :func:`robowing.experiments.sweep.run_sweep`; the file is read back
by the log's one reader, :func:`robowing.experiments.log.read_sweep`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

if TYPE_CHECKING:
    from robowing.experiments.log import Sweep
    from robowing.experiments.protocol import Protocol
    from robowing.experiments.sweep import SweepResult

__all__ = ["sweep", "read_sweep"]


def sweep(
    protocol: "str | os.PathLike | Protocol" = "cheng_deng_2010",
    out: str | os.PathLike | None = None,
    *,
    seed: int | None = None,
    workers: int | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
    viewer_rate: str | float = "auto",
) -> "SweepResult":
    """Run a protocol's runs into an MCAP file, as ``robowing sweep`` does.

    Parameters
    ----------
    protocol : a protocol name in ``data/protocols`` (``"cheng_deng_2010"``, the paper's;
        ``"ci_reduced"``, a small one; ``"translation_fcf"``, ...), a path to a TOML file, or a
        loaded :class:`~robowing.experiments.protocol.Protocol`.
    out : the MCAP file (default ``<protocol>-seed<seed>.mcap`` in the current directory);
        never overwritten without ``force``.
    seed : root seed of the runs' noise (default: the protocol's).
    workers : worker processes (default: the CPU count).
    resume : finish an interrupted sweep (only the missing runs are played).
    force : replace an existing output and discard old parts (not with ``resume``).
    progress : the progress line on stderr.
    viewer_rate : the viewer copies' rate (``/<run>/plot/...``): ``"auto"``, ``"full"`` or Hz
        (docs/log_format.md); the array channels keep every sample.

    Returns the :class:`~robowing.experiments.sweep.SweepResult` (``path``, ``n_runs``,
    ``executed``, ``reused``, ``elapsed_s``); pass it, or its ``path``, to :func:`robowing.fit`
    or :func:`read_sweep`.
    """
    from robowing.experiments.output_files import check_output_file
    from robowing.experiments.protocol import Protocol, load_protocol
    from robowing.experiments.sweep import default_output, run_sweep

    p = protocol if isinstance(protocol, Protocol) else load_protocol(protocol)
    if seed is not None:
        p = p.with_seed(seed)
    path = check_output_file(out if out is not None else default_output(p), "out")
    return run_sweep(p, path, workers=workers, resume=resume, force=force, progress=bool(progress), viewer_rate=viewer_rate)


def read_sweep(
    path: "str | os.PathLike | SweepResult",
    *,
    runs: Iterable[str] | None = None,
    channels: Iterable[str] | None = None,
    recover: bool = False,
) -> "Sweep":
    """Read a sweep file: its metadata and its runs with numpy arrays.

    ``path``: the file (or what :func:`sweep` returned). ``runs``: run ids to read (default all);
    ``channels``: channel names (default all; ``()`` reads the conditions and stroke-averaged
    summaries only — fast). ``recover``: return the intact runs of a damaged file instead of
    refusing it.

    Returns a :class:`~robowing.experiments.log.Sweep`: ``metadata`` (protocol, seed, software
    versions, ...), ``runs`` (:class:`~robowing.experiments.record.RunRecord`: ``condition``,
    ``summary`` of stroke averages, ``channels`` of (T,) or (T,3) arrays named with frame and
    unit, e.g. ``pair/torque_stroke_measured_Nm``), ``run(run_id)``.
    """
    from robowing.experiments.log import read_sweep as _read

    return _read(Path(getattr(path, "path", path)), runs=runs, channels=channels, recover=recover)
