"""One run as the rig logs it: its condition, its time base and named arrays.

This is the unit that the procedure (``experiments.procedure``) produces, the MCAP log writes
and reads, and the analysis consumes. Channel names are paths ``group/side/quantity_unit``;
every array has time as its leading axis, matching ``t_s``. Units are SI unless the name says
otherwise. See ``docs/log_format.md`` for the channel list.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["RunRecord"]


@dataclass(frozen=True)
class RunRecord:
    """A logged run.

    Attributes
    ----------
    run_id : str
        Unique within a sweep, stable for a given protocol (e.g. ``"roll-freq-0.35Hz-8dps"``).
    condition : dict
        JSON-serialisable description of the run (axis, frequency, angular velocity, velocity,
        fluid, seed, ...): enough to re-run it.
    t_s : ndarray, shape (T,)
        Simulated time [s], starting at 0 when the wing starts from rest.
    channels : dict[str, ndarray]
        Named arrays, each of shape (T,) or (T, k).
    summary : dict
        JSON-serialisable stroke-averaged results of the run.
    encodings : dict[str, dict]
        Optional, per channel name: how the log may store that channel compactly (format 2,
        ``experiments.log.layout.ENCODINGS``): ``{"quantum": q}`` — the values are whole
        multiples of ``q`` (ADC codes), stored as integers; ``{"calibrated_from": src, "bias":
        (k,), "matrix": (m, k)}`` — the values are ``(src - bias) @ matrix.T``, recomputed on
        read instead of stored; ``{"sum_of": [[src, columns], ...]}`` (format 3) — the values
        are the sum of those columns of those channels, stored as the bits by which they
        differ from the sum of the stored terms (exact). The writer uses one only where it
        gives back the value it would have stored; the reader returns it with the run.
    """

    run_id: str
    condition: dict[str, Any]
    t_s: np.ndarray
    channels: dict[str, np.ndarray] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    encodings: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.t_s)
        for name, arr in self.channels.items():
            if np.shape(arr)[0] != n:
                raise ValueError(f"channel {name!r}: leading axis {np.shape(arr)[0]} != len(t_s) {n}")
