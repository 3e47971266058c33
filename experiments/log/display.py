"""The viewer copies at a display rate: which samples of a ``/<run>/plot/...`` channel are written.

The viewer copies (``log.layout.PLOT_CHANNELS``) are for plots in Foxglove or rerun; the array
channels they copy stay at the full rate, and the reader returns those. A plot draws a line
through the samples it gets, so a copy need only hold the samples that line needs to stay
within about a pixel of the full-rate trace:

* every ``k``-th sample from the first (:func:`display_step`: ``k`` gives at least
  :data:`SAMPLES_PER_STROKE` samples a stroke by default, or a rate in Hz the user asks for);
* the last sample and the given ends (the measured strokes' window ends);
* and, added until none is left, every sample that the line through the kept ones (linear
  interpolation in time) misses by more than :data:`TOLERANCE` of the channel's range — the
  largest peak-to-peak of its components, the height a plot of the channel spans. The true
  wrenches have one-sample impulses at the rate ramps' ends and the stroke reversals that no
  fixed step keeps.

So the guarantee holds by construction, for any run: ``np.interp(t, t[kept], y[kept])`` is within
``TOLERANCE × range`` of ``y`` at every sample (``tests/test_log_display.py`` checks it on
every run of a sweep). ``viewer_rate`` ``"full"`` keeps every sample, as format 2 did.
"""

from __future__ import annotations

import math

import numpy as np

from robowing.kinematics.config import InputError

__all__ = ["SAMPLES_PER_STROKE", "TOLERANCE", "VIEWER_RATES", "check_viewer_rate", "display_step", "display_rows"]

#: Samples a stroke the default step keeps (before the samples the tolerance adds): a stroke's
#: 2nd–5th harmonics, which shape the wrenches, are drawn to ~1 % by them alone.
SAMPLES_PER_STROKE = 100
#: The most a plot's line through the kept samples may miss a sample by, as a fraction of the
#: channel's range (a pixel of a 200-pixel-high plot).
TOLERANCE = 0.005
#: ``viewer_rate`` words: ``auto`` (:data:`SAMPLES_PER_STROKE`), ``full`` (every sample); or a
#: rate in Hz (a positive number).
VIEWER_RATES = ("auto", "full")


def check_viewer_rate(value, field: str = "viewer_rate") -> str | float:
    """``"auto"``, ``"full"`` or a rate in Hz (> 0, finite) from ``value`` (a word or a number,
    e.g. the CLI's text); one :class:`InputError` line naming ``field`` otherwise."""
    if isinstance(value, str) and value.strip().lower() in VIEWER_RATES:
        return value.strip().lower()
    try:
        hz = float(value)
    except (TypeError, ValueError):
        hz = math.nan
    if isinstance(value, bool) or not (math.isfinite(hz) and hz > 0):
        raise InputError(f"{field} = {value!r}: allowed are auto, full or a rate in Hz > 0")
    return hz


def display_step(t_s: np.ndarray, viewer_rate: str | float, freq_hz: float | None) -> int:
    """The step ``k`` between the samples kept at regular intervals: 1 for ``"full"`` (or a run
    of fewer than 2 samples); for ``"auto"`` the largest giving at least
    :data:`SAMPLES_PER_STROKE` a stroke of ``freq_hz`` (1 without a frequency); for a rate in
    Hz the smallest that does not exceed it."""
    t_s = np.asarray(t_s, dtype=np.float64)
    if viewer_rate == "full" or len(t_s) < 2:
        return 1
    dt = float(t_s[-1] - t_s[0]) / (len(t_s) - 1)
    if not (math.isfinite(dt) and dt > 0):
        return 1
    if viewer_rate == "auto":
        if not (isinstance(freq_hz, (int, float)) and math.isfinite(freq_hz) and freq_hz > 0):
            return 1
        step = 1.0 / (freq_hz * dt * SAMPLES_PER_STROKE)
        return max(1, int(math.floor(step + 1e-9))) if math.isfinite(step) else 1
    step = 1.0 / (float(viewer_rate) * dt)
    return max(1, int(math.ceil(step - 1e-9))) if math.isfinite(step) else 1


def display_rows(t_s: np.ndarray, values: np.ndarray, step: int, ends=(), tolerance: float = TOLERANCE) -> np.ndarray:
    """(m,) the rows of ``values`` (n, c) at ``t_s`` (n,) a viewer copy keeps (module docstring):
    every ``step``-th from 0, the last, ``ends``, and those the line through the kept ones misses
    by more than ``tolerance`` of the channel's range. Sorted, unique."""
    t_s = np.asarray(t_s, dtype=np.float64)
    y = np.asarray(values, dtype=np.float64).reshape(len(t_s), -1)
    n = len(t_s)
    if step <= 1 or n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[::step] = True
    keep[-1] = True
    keep[np.asarray(ends, dtype=np.int64)] = True
    span = np.ptp(y, axis=0).max() if y.size else 0.0
    if not np.all(np.isfinite(y)):
        return np.arange(n)  # a line through NaNs or infinities draws nothing to compare
    limit = tolerance * span
    while True:  # each pass adds every sample still missed; ends when none is (at most n passes)
        rows = np.flatnonzero(keep)
        missed = np.zeros(n, dtype=bool)
        for c in range(y.shape[1]):
            missed |= np.abs(np.interp(t_s, t_s[rows], y[rows, c]) - y[:, c]) > limit
        missed &= ~keep
        if not missed.any():
            return rows
        keep |= missed
