"""The process that draws a fit's figures, started before the fit it draws.

``robowing fit --figures`` waits for three things in turn: reading and fitting the sweep
(~0.7 s on one core), importing matplotlib (~0.6 s) and drawing seven figures (0.3–0.8 s of
CPU each, single-threaded Python in matplotlib). One process forked before the fit imports
matplotlib and loads the fonts (a first figure's extra ~0.3 s) on the other core while the
parent fits; the parent then sends it the fit's result (and for each time course the four
channels of its run), and it draws the figures with workers forked from itself, so every
worker starts with matplotlib loaded and one import serves them all.

    with FigureWorkers() as workers:          # forks now (Linux), before the fit
        fitted = fit(path)
        files = workers.write(fitted.result, fitted.sweep, "figures/", ("png",))

Where ``fork`` is not available, or one worker is asked for, the figures are drawn in the
calling process. The files do not depend on which process draws them.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
from pathlib import Path

__all__ = ["FigureWorkers", "TIME_COURSE_CHANNELS"]

#: The channels a time-course figure reads from its run (``figures.time_course_figure``).
TIME_COURSE_CHANNELS = (
    "right/measured/wrench_stroke", "left/measured/wrench_stroke",
    "pair/torque_stroke_measured_Nm", "pair/torque_stroke_true_Nm",
)  # fmt: skip


def _warm_up() -> None:
    """In the drawing process: import matplotlib, its Agg canvas, the PNG writer and the
    figures, before the fork to the workers. (Drawing a figure here would not warm the
    workers: matplotlib clears its font cache in a forked child.)"""
    import PIL.PngImagePlugin  # noqa: F401 — imported by the first PNG otherwise
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401

    from robowing.analysis.figures import Figure  # noqa: F401 — the import is the point


def trimmed_sweep(sweep, run_ids):
    """``sweep`` with only the runs ``run_ids`` and, of their channels, the time course's:
    what the drawing process is sent (a whole run is ~1.7 MB pickled, these four channels ~0.3)."""
    runs = [dataclasses.replace(r, channels={k: r.channels[k] for k in TIME_COURSE_CHANNELS if k in r.channels}) for r in sweep.runs if r.run_id in run_ids]
    return dataclasses.replace(sweep, runs=runs)


#: In the drawing process and the workers it forks: what they draw from.
_SHARED: tuple | None = None


def _draw_shared(job) -> list[Path]:
    from robowing.analysis.figures import draw_job

    result, sweep, d, formats = _SHARED
    return draw_job(result, sweep, d, job, formats)


def _drawing_process(conn, other_end, n: int) -> None:
    """The process forked ahead: warm up, wait for the one set of jobs, draw them with ``n``
    workers forked from itself (so each starts with matplotlib loaded), send the files back."""
    global _SHARED
    other_end.close()  # the parent's end: closed here, so a parent that dies gives EOF below
    try:
        _warm_up()
    except Exception:  # noqa: BLE001 — a real failure shows again when the figures are drawn
        pass
    try:
        result, sweep, d, jobs, order, formats = conn.recv()
    except (EOFError, OSError):  # the parent left without figures (an error in the fit)
        return
    try:
        _SHARED = (result, sweep, d, formats)
        with multiprocessing.get_context("fork").Pool(n) as pool:
            drawn = pool.map(_draw_shared, [jobs[i] for i in order], chunksize=1)
        by_job = dict(zip(order, drawn))
        reply = ("ok", [p for i in range(len(jobs)) for p in by_job[i]])
    except BaseException as exc:  # noqa: BLE001 — handed to the parent, which raises it
        reply = ("error", exc)
    try:
        conn.send(reply)
    except Exception as exc:  # noqa: BLE001 — an exception that does not pickle: its line
        conn.send(("error", RuntimeError(f"{type(reply[1]).__name__}: {reply[1]}" if reply[0] == "error" else str(exc))))


class FigureWorkers:
    """One process forked at construction (Linux) that imports matplotlib while the caller
    fits, then draws the figures with ``n`` workers forked from it (default: the CPU count, at
    most 4). A context manager: the process is ended on exit."""

    def __init__(self, n: int | None = None):
        self.n = n if n is not None else min(4, os.cpu_count() or 1)
        self._conn = None
        self._proc = None
        self._sent = False
        if self.n > 1 and "fork" in multiprocessing.get_all_start_methods():
            # The fit's own modules (no matplotlib), imported here before the fork: the fit needs
            # them anyway, and the drawing process then inherits them instead of importing them
            # a second time on the core it shares with the fit.
            import robowing.analysis.fit_report  # noqa: F401
            import robowing.rig.reynolds  # noqa: F401

            ctx = multiprocessing.get_context("fork")
            mine, theirs = ctx.Pipe()
            self._proc = ctx.Process(target=_drawing_process, args=(theirs, mine, self.n), name="robowing-figures")
            self._proc.start()
            theirs.close()
            self._conn = mine

    def __enter__(self) -> "FigureWorkers":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def close(self) -> None:
        if self._proc is None:
            return
        self._conn.close()
        if not self._sent:  # no figures asked of it (the fit failed): it may still be importing
            self._proc.terminate()
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():  # interrupted while drawing
            self._proc.terminate()
            self._proc.join()
        self._proc = None

    def write(self, result, sweep, directory: str | os.PathLike, formats) -> list[Path]:
        """Every figure of ``result`` (``figures.write_figures``' files, in its order); once."""
        from robowing.analysis.figure_list import plan_figures

        d, jobs, order, formats = plan_figures(result, directory, formats)
        if self._proc is None or len(jobs) <= 1:
            from robowing.analysis.figures import draw_job

            return [p for job in jobs for p in draw_job(result, sweep, d, job, formats)]
        from robowing.analysis.fit_report import time_course_run

        courses = {tc.run_id for axis in {a for k, a in jobs if k == "timecourse"} if (tc := time_course_run(result.runs, axis, result.refs))}
        self._conn.send((result, trimmed_sweep(sweep, courses), d, jobs, order, formats))
        self._sent = True
        try:
            status, value = self._conn.recv()
        except EOFError:
            raise RuntimeError("the figure-drawing process ended without a reply") from None
        if status == "error":
            raise value
        return value
