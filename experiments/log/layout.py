"""The sweep log's layout: what the one writer and the one reader of a sweep file agree on.

The format name, the channels kept in float64, the viewer copies, the metadata record names,
the metadata encoding (strings as they are, anything else as canonical JSON under
``<key>_json``), the software versions stored with a sweep and the error a damaged file
raises. ``experiments.log`` describes the whole layout; ``docs/log_format.md`` is the
user's description.
"""

from __future__ import annotations

import functools
import importlib.metadata
import json
import platform
import tomllib
import zlib
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import zstandard

from robowing.experiments.log.schemas import VALUE_FIELDS, WIDEN
from robowing.kinematics.config import InputError

__all__ = ["FORMAT", "READABLE_FORMATS", "FLOAT64_CHANNELS", "PLOT_CHANNELS", "PLOT_MEANS", "MEASURED_CHANNEL", "RUN_METADATA", "MAX_CHANNEL_ID",
           "LogError", "to_json", "software_versions", "run_channel_count"]  # fmt: skip

#: Identifies the layout the writer writes; the reader reads :data:`READABLE_FORMATS`.
#: Format 2 (issue 29): packed batches (``log.schemas.FILTERS``), gauge voltages as ADC codes,
#: the calibrated sensor wrench recomputed on read, the stroke means' viewer lines as their two
#: ends. Format 3 (issue 29, second pass): second and third differences among the filters, the
#: pair wrenches stored as their bits' differences from the sums they are
#: (:func:`summed_values`), the viewer copies at a display rate (``log.display``). Formats 1
#: and 2 read as before.
FORMAT = "robowing-sweep/3"
READABLE_FORMATS = ("robowing-sweep/1", "robowing-sweep/2", FORMAT)

#: Array channels kept in float64 (fnmatch patterns on the channel name); see ``experiments.log``.
FLOAT64_CHANNELS = ("t_s",)

#: Viewer copies, one message per sample on ``/<run_id>/plot/<name>`` (unit suffix swapped):
#: record channel (T, 3) -> (schema, scale, unit). Torques about roll/pitch/yaw in N·mm, forces
#: along x/y/z in mN, the units of the paper's plots.
PLOT_CHANNELS = {
    "pair/torque_stroke_measured_Nm": ("axis", 1e3, "Nmm"),
    "pair/torque_stroke_true_Nm": ("axis", 1e3, "Nmm"),
    "pair/force_stroke_measured_N": ("vector", 1e3, "mN"),
    "pair/force_stroke_true_N": ("vector", 1e3, "mN"),
}

#: Stroke-averaged results (3-vectors in the run's summary) drawn as viewer channels: the
#: value at every sample of the measured strokes (``MEASURED_CHANNEL``), so that it plots as a
#: level line over the instantaneous signal it averages, on ``/<run_id>/plot/pair/<key>``.
PLOT_MEANS = {
    "torque_stroke_measured_mean_Nm": ("axis", 1e3, "Nmm"),
    "torque_stroke_true_mean_Nm": ("axis", 1e3, "Nmm"),
    "force_stroke_measured_mean_N": ("vector", 1e3, "mN"),
    "force_stroke_true_mean_N": ("vector", 1e3, "mN"),
}
MEASURED_CHANNEL = "run/measured"

#: Name of the metadata record that closes each run: ``robowing.run/<run_id>`` (one name per
#: run, since viewers merge metadata records of the same name).
RUN_METADATA = "robowing.run/"

#: Key of the CRC-32 that ends every robowing metadata record (8 hex digits): over the record's
#: other entries, and for a run's closing record first over the run's channel records. The
#: chunks carry their own CRCs; with these, every byte a run is rebuilt from is checked, so a
#: damaged file's runs are recovered only when intact (``log.reader``).
CRC_KEY = "crc32"

MAGIC = b"\x89MCAP0\r\n"
#: MCAP channel ids are 16-bit (0 is not used).
MAX_CHANNEL_ID = 0xFFFF
MESSAGE_HEADER = 2 + 4 + 8 + 8  # channel id, sequence, log time, publish time


class LogError(InputError):
    """A sweep file that cannot be read as written: damaged, truncated or not a sweep."""



def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


def to_json(obj) -> str:
    """Canonical JSON (sorted keys, no spaces; numpy scalars and arrays as numbers and lists)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_jsonable)


def encode_map(d: Mapping[str, Any]) -> dict[str, str]:
    """A metadata map: strings as they are, anything else as JSON under ``<key>_json``."""
    out = {}
    for k, v in d.items():
        if isinstance(v, str):
            out[k] = v
        else:
            out[f"{k}_json"] = to_json(v)
    return dict(sorted(out.items()))


#: The channels a run needs for its 3-D scene (``log.scene``), and how many that scene takes.
SCENE_NEEDS = ("kinematics/phi_rad", "kinematics/psi_rad", "kinematics/R_stroke_to_lab", "kinematics/origin_lab_m")
SCENE_CHANNELS = 3


def run_channel_count(names) -> int:
    """Channels one run with record channels ``names`` takes in a sweep file, at most: its time
    base, each array channel and the viewer copies they allow (:data:`PLOT_CHANNELS`, and
    :data:`PLOT_MEANS` when the run has :data:`MEASURED_CHANNEL`), and the 3-D scene's
    channels when it has :data:`SCENE_NEEDS`. A file holds at most :data:`MAX_CHANNEL_ID` channels."""
    names = set(names) - {"t_s"}
    scene = SCENE_CHANNELS if set(SCENE_NEEDS) <= names else 0
    return 1 + len(names) + len(names & set(PLOT_CHANNELS)) + (len(PLOT_MEANS) if MEASURED_CHANNEL in names else 0) + scene


_WRENCH = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")
#: Unit by name suffix, longest first; the name's last word decides (``docs/log_format.md``).
_SUFFIX_UNITS = (("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_Nm", "N·m"), ("_rad", "rad"), ("_N", "N"), ("_V", "V"), ("_m", "m"), ("_s", "s"))


def channel_units(name: str, shape) -> dict[str, str]:
    """See :func:`_channel_units` (cached: every run of a sweep asks for the same ~50 names)."""
    width = int(np.prod(shape[1:])) if len(shape) > 1 else 1
    return dict(_channel_units(name, width))


@functools.lru_cache(maxsize=4096)
def _channel_units(name: str, width: int) -> tuple[tuple[str, str], ...]:
    return tuple(_units_of(name, (0, width)).items())


def _units_of(name: str, shape) -> dict[str, str]:
    """Channel-metadata entries naming the units of array channel ``name`` of ``shape``:
    ``unit`` (one line), and for a vector channel ``components`` and ``units`` (one
    ``component:unit`` per column, comma-separated) — a wrench's columns are
    ``Fx,Fy,Fz`` in N and ``Tx,Ty,Tz`` in N·m — and ``frame`` where the name says it. Empty for
    a name whose unit it cannot tell."""
    stem = name.rsplit("/", 1)[-1]
    width = int(np.prod(shape[1:])) if len(shape) > 1 else 1
    out: dict[str, str] = {}
    if name == "t_s":
        return {"unit": "s", "frame": "simulated time from the run's start"}
    if stem == "measured" or stem == "overload":
        out["unit"] = "bool"
        if width == 6:
            out["components"] = ",".join(_WRENCH)
    elif stem.startswith("R_"):
        out["unit"] = "1 (rotation matrix, row-major: R[i][j] at column 3 i + j)"
    elif stem.startswith("wrench") or "_wrench" in stem:
        out["unit"] = "N (Fx, Fy, Fz), N·m (Tx, Ty, Tz)"
        out["components"] = ",".join(_WRENCH)
        out["units"] = "Fx:N,Fy:N,Fz:N,Tx:N·m,Ty:N·m,Tz:N·m"
    elif stem == "gauge_V":
        out["unit"] = "V"
        out["components"] = ",".join(f"gauge{k}" for k in range(width))
        out["units"] = ",".join(f"gauge{k}:V" for k in range(width))
    else:
        for suffix, unit in _SUFFIX_UNITS:
            if stem.endswith(suffix):
                out["unit"] = unit
                if width == 3:
                    comps = ("roll", "pitch", "yaw") if unit == "N·m" else ("x", "y", "z")
                    out["components"] = ",".join(comps)
                    out["units"] = ",".join(f"{c}:{unit}" for c in comps)
                break
    if stem.startswith("R_"):
        out["frame"] = "columns: the first frame's axes in the second (docs/frames.md)"
    elif "_stroke" in stem or stem.endswith("stroke"):
        out["frame"] = "stroke plane S (docs/frames.md)"
    elif stem.endswith("_sensor"):
        out["frame"] = "sensor F, about its reference point (docs/frames.md)"
    elif "_lab" in stem:
        out["frame"] = "lab L (docs/frames.md)"
    return out


def library_name() -> str:
    """The MCAP header's ``library``: robowing's version and those of the libraries that shape
    the file (the sweep's metadata holds the full list, :func:`software_versions`)."""
    v = software_versions()
    return f"robowing {v['robowing']}; python {v['python']}; numpy {v['numpy']}; mcap {v['mcap']}; protobuf {v['protobuf']}; zstandard {v['zstandard']}"


def entries_crc(entries: Mapping[str, str], crc: int = 0) -> str:
    """The :data:`CRC_KEY` value of a metadata record's ``entries`` (all but that key, in key
    order, as canonical JSON), continuing ``crc``."""
    canonical = json.dumps([[k, entries[k]] for k in sorted(entries) if k != CRC_KEY], separators=(",", ":"))
    return f"{zlib.crc32(canonical.encode(), crc):08x}"


def entries_intact(entries: Mapping[str, str], crc: int = 0) -> bool:
    """Whether a record's entries match their CRC. Files written before the CRC entries have
    none: their chunk and data-section CRCs still guard them."""
    return CRC_KEY not in entries or entries[CRC_KEY] == entries_crc(entries, crc)


def decode_map(d: Mapping[str, str]) -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if k == CRC_KEY:
            continue
        if k.endswith("_json"):
            out[k[: -len("_json")]] = json.loads(v)
        else:
            out[k] = v
    return out


def stored_dtype(name: str, arr: np.ndarray) -> str:
    dt = np.dtype(arr.dtype)
    if dt == np.float64 and not any(fnmatchcase(name, p) for p in FLOAT64_CHANNELS):
        return "float32"
    key = WIDEN.get(dt.name, dt.name)
    if key not in VALUE_FIELDS:
        raise InputError(f"channel {name!r}: dtype {dt.name} cannot be logged (numbers and bools only)")
    return key


def quantised_values(codes: np.ndarray, quantum: float) -> np.ndarray:
    """(float64) the values integer ``codes`` of a channel with a ``quantum`` stand for."""
    return np.asarray(codes, dtype=np.float64) * quantum


def calibrated_values(source: np.ndarray, bias, matrix) -> np.ndarray:
    """(float64) a calibrated channel from its source (float64, (T, k)): ``(source − bias) Cᵀ``,
    as ``sensor_model.calibration`` computes it (the same operations, so the same bits)."""
    return (np.asarray(source, dtype=np.float64) - np.asarray(bias, dtype=np.float64)) @ np.asarray(matrix, dtype=np.float64).T


def summed_prediction(sources, terms) -> np.ndarray:
    """(float32) the sum a summed channel is stored against: ``terms`` is a list of
    ``[channel, columns]``, ``sources`` maps each channel to its stored (float32) values; the
    columns of each are added in float64, in the list's order, and rounded to float32 once."""
    total = None
    for name, cols in terms:
        part = np.asarray(sources[name], dtype=np.float32).astype(np.float64)[:, list(cols)]
        total = part if total is None else total + part
    return total.astype(np.float32)


def summed_residual(values: np.ndarray, prediction: np.ndarray) -> np.ndarray:
    """(int32) what a summed channel stores: its float32 values' bits minus those of the
    prediction (:func:`summed_prediction`), modulo 2^32 — zero where the sum of the stored
    sources rounds to the same float32, small where it differs by a few units in the last place."""
    a = np.ascontiguousarray(values, dtype=np.float32).view(np.uint32)
    b = np.ascontiguousarray(prediction, dtype=np.float32).view(np.uint32)
    return (a - b).view(np.int32)


def summed_values(residual: np.ndarray, prediction: np.ndarray) -> np.ndarray:
    """(float32) a summed channel's values from its stored residual and its prediction: the
    exact inverse of :func:`summed_residual`, bit for bit."""
    b = np.ascontiguousarray(prediction, dtype=np.float32).view(np.uint32)
    return (b + np.ascontiguousarray(residual, dtype=np.int32).view(np.uint32)).view(np.float32)


def calibration_source(name: str) -> str | None:
    """The channel a calibrated channel ``name`` may be recomputed from (``*/wrench_sensor``:
    ``*/gauge_V``), so that the reader reads it when only the calibrated one is asked for."""
    return name[: -len("wrench_sensor")] + "gauge_V" if name.endswith("/wrench_sensor") else None


def times_ns(t_s: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.uint64)


def plot_topic(run_id: str, name: str, unit: str) -> str:
    """``/<run_id>/plot/<name>`` with its SI unit suffix (``_Nm``, ``_N``) replaced by ``unit``."""
    stem = name.rsplit("_", 1)[0]
    return f"/{run_id}/plot/{stem}_{unit}"


def software_versions() -> dict[str, str]:
    """Versions of robowing and of the libraries that shape the numbers and the file (looked
    up once per process: ``importlib.metadata`` takes ~2 ms a call, and every part asks)."""
    return dict(_software_versions())


@functools.lru_cache(maxsize=1)
def _software_versions() -> dict[str, str]:
    import google.protobuf
    import mcap
    import scipy

    try:
        robowing = importlib.metadata.version("robowing")
    except importlib.metadata.PackageNotFoundError:  # a checkout on PYTHONPATH, not installed
        pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
        try:
            robowing = tomllib.loads(pyproject.read_text())["project"]["version"]
        except (OSError, KeyError, ValueError):
            robowing = "unknown"
    return {
        "robowing": robowing,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "mcap": mcap.__version__,
        "protobuf": google.protobuf.__version__,
        "zstandard": zstandard.__version__,
    }

