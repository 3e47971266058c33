"""The sweep log's reader: ``read_sweep`` and ``read_run``, one linear pass with every CRC checked.

The reader makes one pass over the records, as the ``mcap`` package's ``NonSeekingReader``
does, checking the data-section, chunk and summary CRCs; it parses only the records it needs
(with the package's record classes) and decompresses only the chunks of the runs and channels
asked for, so the same code reads a healthy file and salvages a damaged one. The layout it
reads is described in ``experiments.log``.
"""

from __future__ import annotations

import io
import json
import os
import struct
import zlib
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, Iterable, Mapping

import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Metadata

from robowing.experiments.log.layout import (
    FORMAT, MAGIC, MESSAGE_HEADER, READABLE_FORMATS, RUN_METADATA, LogError, calibrated_values, calibration_source, decode_map, entries_intact,
    quantised_values, summed_prediction, summed_values,
)  # fmt: skip
from robowing.experiments.log.schemas import WIDEN, decode_batch
from robowing.experiments.record import RunRecord

__all__ = ["Sweep", "read_sweep", "read_run", "recovered_name", "as_recorded"]



@dataclass
class Sweep:
    """A sweep read back: its metadata and its runs, in protocol order.

    Attributes
    ----------
    path : the file.
    metadata : the ``robowing.sweep`` record (``protocol``, ``parameters``, ``seed``,
        ``run_ids``, ``software``, ``format``, ...), JSON values decoded.
    runs : list of :class:`RunRecord`, arrays in their stored dtype.
    run_info : run_id -> {"index", "seed", "channels"} as stored with each run.
    complete : False when the file is damaged and ``recover=True`` returned what survived.
    damage : one line describing the damage, or None.
    """

    path: Path
    metadata: dict[str, Any]
    runs: list[RunRecord]
    run_info: dict[str, dict[str, Any]] = field(default_factory=dict)
    complete: bool = True
    damage: str | None = None

    @property
    def run_ids(self) -> list[str]:
        return [r.run_id for r in self.runs]

    def run(self, run_id: str) -> RunRecord:
        for r in self.runs:
            if r.run_id == run_id:
                return r
        raise KeyError(run_id)


class _Damage(Exception):
    """Internal: the scan hit damage; carries one line."""


def _parse_chunk_messages(records: bytes, wanted: set[int]) -> Iterable[tuple[int, bytes]]:
    """(channel id, message data) for the messages of ``wanted`` channels in a chunk's records."""
    buf = memoryview(records)
    pos, n = 0, len(buf)
    while pos < n:
        if pos + 9 > n:
            raise _Damage("chunk records cut short")
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        body = pos + 9
        pos = body + length
        if pos > n:
            raise _Damage("chunk record overruns its chunk")
        if opcode != Opcode.MESSAGE:
            continue
        (cid,) = struct.unpack_from("<H", buf, body)
        if cid in wanted:
            yield cid, bytes(buf[body + MESSAGE_HEADER : pos])


class _RunBuilder:
    """Collects one run's arrays while the file is scanned.

    Batches are kept as they arrive and assembled only when the run's closing record has
    verified the channel records (its CRC): a corrupted shape never sizes an allocation."""

    def __init__(self):
        self.channels: dict[int, dict] = {}  # channel id -> {name, dtype, stored, shape, batches, filled}
        self.crc = 0  # over this run's channel records, then its closing record's entries
        self.damage: str | None = None  # the first damage in this run's records
        self.skipped: list[tuple[memoryview, int]] = []  # channel records passed over (body, offset)
        self.needed: set[str] = set()  # terms of summed channels asked for, still to come

    def add_channel(self, ch: Channel) -> None:
        m = ch.metadata
        if m.get("role") not in ("time", "array"):
            return
        shape = json.loads(m["shape"])
        if not isinstance(shape, list) or not shape or not all(isinstance(k, int) and k >= 0 for k in shape):
            raise _Damage(f"channel {m.get('channel')!r} has shape {m['shape']!r}")
        entry = {
            "name": m["channel"], "dtype": m["dtype"], "stored": m["stored_dtype"], "shape": tuple(shape),
            "batches": [], "filled": 0,
        }  # fmt: skip
        if "quantum" in m:  # format 2: integer codes of this quantum
            entry["quantum"] = float(m["quantum"])
        if "calibrated_from" in m:  # format 2: no messages, recomputed from its source
            entry["calibration"] = {"calibrated_from": m["calibrated_from"], "bias": json.loads(m["bias_json"]), "matrix": json.loads(m["matrix_json"])}
        if "sum_of_json" in m:  # format 3: the residual of the bits from the sum of its terms
            terms = json.loads(m["sum_of_json"])
            if not isinstance(terms, list) or not terms or not all(isinstance(t, list) and len(t) == 2 and isinstance(t[0], str) for t in terms):
                raise _Damage(f"channel {m.get('channel')!r} has sum_of {m['sum_of_json']!r}")
            entry["sum_of"] = terms
        self.channels[ch.id] = entry

    def names(self) -> set[str]:
        return {c["name"] for c in self.channels.values()}

    def add_batch(self, cid: int, data: bytes) -> None:
        c = self.channels[cid]
        r0, rows = decode_batch(data)
        if rows.shape[1:] != c["shape"][1:] or r0 + len(rows) > c["shape"][0] or rows.dtype != np.dtype(c["stored"]):
            raise _Damage(f"batch of {c['name']} does not fit its shape {c['shape']}")
        c["batches"].append((r0, rows))
        c["filled"] += len(rows)

    def finish(self, info: dict[str, Any], keep: set[str] | None = None) -> RunRecord:
        """The run's record (``keep``: the channel names asked for, None: all; a calibrated
        channel's source is read with it and dropped here unless asked for)."""
        arrays, exact, encodings, calibrated, summed = {}, {}, {}, [], []
        for c in self.channels.values():
            if "calibration" in c:
                calibrated.append(c)
                continue
            if c["filled"] != c["shape"][0]:
                raise _Damage(f"channel {c['name']} has {c['filled']} of {c['shape'][0]} rows")
            arr = np.empty(c["shape"], dtype=c["stored"])
            for r0, rows in c["batches"]:
                arr[r0 : r0 + len(rows)] = rows
            if "quantum" in c:  # the values the codes stand for, returned as format 1 stored them
                exact[c["name"]] = quantised_values(arr, c["quantum"])
                arr = exact[c["name"]].astype(np.float32)
                encodings[c["name"]] = {"quantum": c["quantum"]}
            elif "sum_of" in c:  # after the plain channels, which it is summed from
                summed.append((c, arr))
                continue
            elif c["dtype"] in WIDEN:
                arr = arr.astype(c["dtype"])
            arrays[c["name"]] = arr
        for c in calibrated:
            cal = c["calibration"]
            src = cal["calibrated_from"]
            if src not in arrays:
                raise _Damage(f"channel {c['name']} is calibrated from {src!r}, which the run lacks")
            values = calibrated_values(exact.get(src, arrays[src].astype(np.float64)), cal["bias"], cal["matrix"])
            if values.shape != c["shape"]:
                raise _Damage(f"channel {c['name']}: its calibration gives shape {values.shape}, not {c['shape']}")
            arrays[c["name"]] = values.astype(np.float32)
            encodings[c["name"]] = dict(cal)
        for c, residual in summed:
            terms = c["sum_of"]
            for src, cols in terms:
                if src not in arrays or arrays[src].dtype != np.float32 or arrays[src].ndim != 2:
                    raise _Damage(f"channel {c['name']} is summed from {src!r}, which the run lacks")
                if not all(isinstance(k, int) and 0 <= k < arrays[src].shape[1] for k in cols) or len(cols) != c["shape"][-1]:
                    raise _Damage(f"channel {c['name']}: its terms do not give its shape {c['shape']}")
            arrays[c["name"]] = summed_values(residual, summed_prediction(arrays, terms))
            encodings[c["name"]] = {"sum_of": terms}
        if "t_s" not in arrays:
            raise _Damage("run without its time base t_s")
        arrays = {c["name"]: arrays[c["name"]] for c in self.channels.values()}  # in the file's order
        t_s = arrays.pop("t_s")
        if keep is not None:
            arrays = {k: v for k, v in arrays.items() if k in keep}
            encodings = {k: v for k, v in encodings.items() if k in arrays}
        return RunRecord(run_id=info["run_id"], condition=info["condition"], t_s=t_s, channels=arrays, summary=info["summary"], encodings=encodings)


def _read_record(cls, body: bytes, at: int):
    """``cls.read`` of a record body (the ``mcap`` package's record classes); a body that does
    not parse is damage at its byte offset. The record classes raise ``McapError`` (e.g.
    ``EndOfFile`` for a string or map whose length field points past the body), ``struct.error``
    or ``UnicodeDecodeError`` on garbage."""
    try:
        return cls.read(ReadDataStream(io.BytesIO(body)))
    except (McapError, struct.error, ValueError, UnicodeDecodeError) as exc:
        raise _Damage(f"unreadable {cls.__name__.lower()} record at byte {at} ({type(exc).__name__})") from None


def _decode_chunk(chunk: Chunk) -> bytes:
    """A chunk's records, decompressed and checked against its CRC."""
    if chunk.compression != "zstd":
        raise _Damage(f"chunk compression {chunk.compression!r} unexpected")
    try:
        # The frame states its own size; a corrupted one must not size the allocation.
        if zstandard.frame_content_size(chunk.data) != chunk.uncompressed_size:
            raise _Damage("chunk size does not match its compressed frame")
        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    except zstandard.ZstdError as exc:
        raise _Damage(f"chunk does not decompress ({exc})") from None
    if len(data) != chunk.uncompressed_size or zlib.crc32(data) != chunk.uncompressed_crc:
        raise _Damage("chunk CRC mismatch")
    return data


class _Scan:
    """One linear pass over a file with every CRC checked (see :func:`_scan`)."""

    def __init__(self, runs: set[str] | None, channels: set[str] | None):
        self.want_runs, self.keep_channels = runs, channels
        # A calibrated channel (format 2) is recomputed from its source: read that too.
        self.want_channels = None if channels is None else channels | {s for n in channels if (s := calibration_source(n))}
        self.meta: dict[str, Any] | None = None
        self.records: list[RunRecord] = []
        self.infos: dict[str, dict] = {}
        self.intact: list[str] = []  # every run id whose records are intact, selected or not
        self.damage: str | None = None
        self.builder = _RunBuilder()
        self.pending: Chunk | None = None
        self.pending_ids: list[int] = []

    def note(self, damage: str) -> None:
        self.damage = self.damage or damage

    def flush_pending(self) -> None:
        if self.pending is None:
            return
        chunk, ids = self.pending, set(self.pending_ids)
        self.pending = None
        self.pending_ids.clear()
        wanted = {cid for cid in ids if cid in self.builder.channels}
        if wanted:
            for cid, msg in _parse_chunk_messages(_decode_chunk(chunk), wanted):
                self.builder.add_batch(cid, msg)

    def record(self, opcode: int, raw: memoryview, at: int) -> None:
        """One record of the data section (``raw``: opcode, length and body)."""
        body = raw[9:]
        if opcode == Opcode.CHUNK:
            self.flush_pending()
            self.pending = _read_record(Chunk, body, at)
            return
        if opcode == Opcode.MESSAGE_INDEX:
            if len(body) < 2:
                raise _Damage(f"unreadable message index record at byte {at}")
            if self.pending is not None:
                self.pending_ids.append(struct.unpack_from("<H", body)[0])
            return
        self.flush_pending()
        if opcode == Opcode.CHANNEL:
            self.builder.crc = zlib.crc32(raw, self.builder.crc)
            if self.meta is None:
                raise _Damage("channel before the sweep metadata")
            runs, channels = self.want_runs, self.want_channels
            if channels is not None:
                channels = channels | self.builder.needed
            if (runs is not None or channels is not None) and not self._may_want(body, runs, channels):
                # Not asked for: its CRC is counted, its metadata map not parsed; kept aside in
                # case a summed channel of the run that is asked for names it as a term.
                if channels is not None and self._may_want(body, runs, None):
                    self.builder.skipped.append((body, at))
                return
            rec = _read_record(Channel, body, at)
            name = rec.metadata.get("channel")
            if (runs is None or rec.metadata.get("run_id") in runs) and (channels is None or name in channels or name == "t_s"):
                self._add_channel(rec, at)
        elif opcode == Opcode.METADATA:
            rec = _read_record(Metadata, body, at)
            if rec.name == "robowing.sweep" and self.meta is None:
                if not entries_intact(rec.metadata, 0):
                    raise _Damage("the sweep's metadata record fails its CRC")
                self.meta = decode_map(rec.metadata)
                if self.meta.get("format") not in READABLE_FORMATS:
                    raise _Damage(f"format {self.meta.get('format')!r}, expected one of {', '.join(map(repr, READABLE_FORMATS))}")
            elif rec.name.startswith(RUN_METADATA):
                self.close_run(rec, at)

    def _add_channel(self, rec: Channel, at: int) -> None:
        """Add a channel to the run; a summed one's terms are read with it (those passed over
        already, and those still to come)."""
        try:
            self.builder.add_channel(rec)
        except (KeyError, ValueError, TypeError):
            raise _Damage(f"channel record at byte {at} lacks its layout entries") from None
        terms = self.builder.channels.get(rec.id, {}).get("sum_of")
        if not terms or self.want_channels is None:
            return
        wanted = {t[0] for t in terms} - self.builder.names()
        self.builder.needed |= wanted
        for body, where in list(self.builder.skipped):
            if self._may_want(body, None, wanted):
                self.builder.skipped.remove((body, where))
                self._add_channel(_read_record(Channel, body, where), where)

    @staticmethod
    def _may_want(body, runs: set[str] | None, channels: set[str] | None) -> bool:
        """Whether a channel record (``body``) can be one of ``runs`` and ``channels``, from its
        topic ``/<run_id>/<channel>`` alone (a run id holds no '/'): parsing the metadata map
        of every channel was most of reading a few channels of a sweep. A record too short to
        tell is parsed (and its damage found there)."""
        if len(body) < 8:
            return True
        (n,) = struct.unpack_from("<I", body, 4)
        try:
            topic = bytes(body[8 : 8 + n]).decode()
        except UnicodeDecodeError:
            return True
        run_id, _, name = topic[1:].partition("/")
        if not topic.startswith("/") or not name:
            return True
        return (runs is None or run_id in runs) and (channels is None or name in channels or name == "t_s")

    def close_run(self, rec: Metadata, at: int) -> None:
        builder, self.builder = self.builder, _RunBuilder()
        if builder.damage is not None:
            return
        if not entries_intact(rec.metadata, builder.crc):
            self.note(f"run record at byte {at} fails its CRC")
            return
        info = decode_map(rec.metadata)
        run_id = info["run_id"]
        if self.want_runs is None or run_id in self.want_runs:
            try:
                record = builder.finish(info, self.keep_channels)
            except _Damage as exc:  # this run's loss only: the next run has its own builder
                self.note(str(exc))
                return
            self.records.append(record)
            self.infos[run_id] = {"index": int(info["index"]), "seed": info.get("seed"), "channels": info["channels"]}
        self.intact.append(run_id)

    def run_damaged(self, damage: str) -> None:
        """Damage inside a run's records: that run is lost, the scan goes on to the next."""
        self.note(damage)
        self.builder.damage = self.builder.damage or damage
        self.pending = None
        self.pending_ids.clear()


def _scan(path: Path, runs: set[str] | None, channels: set[str] | None) -> _Scan:
    """One linear pass over the file, every CRC checked: the data section's, each chunk's, each
    run's (its channel records and closing entries, ``log.layout.entries_crc``) and the
    summary's. Damage inside a run's records loses that run and the scan goes on; damage to the
    record framing (a length that runs past the end, a missing data end) stops it. What was
    intact is returned with the first damage found."""
    scan = _Scan(runs, channels)
    try:
        with open(path, "rb") as f:
            for opcode, raw, at in _data_records(f):
                try:
                    scan.record(opcode, raw, at)
                except _Damage as exc:
                    if scan.meta is None:
                        raise
                    scan.run_damaged(str(exc))
            scan.flush_pending()
            if scan.meta is None:
                raise _Damage("no robowing.sweep metadata")
            _check_summary(f, f.tell())
    except _Damage as exc:
        scan.note(str(exc))
    except (ValueError, KeyError, TypeError, UnicodeDecodeError, struct.error) as exc:  # decoded entries that are garbage
        first = str(exc).splitlines()[0] if str(exc) else ""
        scan.note(f"unreadable record ({type(exc).__name__}: {first})")
    return scan


def _data_records(f: BinaryIO) -> Iterable[tuple[int, memoryview, int]]:
    """(opcode, raw record, its byte offset) of every record of the data section, in file
    order, then the data-section CRC checked against the data-end record. Short reads, bad
    magic or a bad CRC are damage."""
    size = os.fstat(f.fileno()).st_size
    head = f.read(len(MAGIC))
    if head != MAGIC:
        raise _Damage("not an MCAP file (bad magic)")
    crc = zlib.crc32(head)
    while True:
        at = f.tell()
        prefix = f.read(9)
        if len(prefix) < 9:
            raise _Damage("truncated: the file ends before the end of its data section")
        opcode, length = struct.unpack("<BQ", prefix)
        if length > size - at - 9:
            raise _Damage(f"truncated or corrupted: the record at byte {at} runs past the end of the file")
        raw = memoryview(prefix + f.read(length))
        if opcode == Opcode.DATA_END:
            if length < 4:
                raise _Damage(f"unreadable data end record at byte {at}")
            (expected,) = struct.unpack_from("<I", raw, 9)
            if expected != 0 and expected != crc:
                raise _Damage("data section CRC mismatch")
            return
        crc = zlib.crc32(raw, crc)
        yield opcode, raw, at


def _check_summary(f: BinaryIO, data_end: int) -> None:
    """The footer and the summary section's CRC (the reader itself never needs the summary),
    and that the summary starts where the data section ended (``data_end``): a record turned
    into a data end by a corrupted opcode must not end the file early unnoticed."""
    end = f.seek(0, io.SEEK_END)
    footer_start = end - len(MAGIC) - (1 + 8 + 8 + 8 + 4)
    f.seek(footer_start)
    tail = f.read()
    if len(tail) != 29 + len(MAGIC) or tail[-len(MAGIC) :] != MAGIC or tail[0] != Opcode.FOOTER:
        raise _Damage("no footer (truncated)")
    summary_start, summary_offset_start, summary_crc = struct.unpack_from("<QQI", tail, 9)
    if summary_start == 0 or summary_start > footer_start:
        raise _Damage("summary section missing")
    if summary_start != data_end:
        raise _Damage(f"the data section ends at byte {data_end} but the summary starts at byte {summary_start}")
    f.seek(summary_start)
    summary = f.read(footer_start - summary_start)
    crc = zlib.crc32(summary)
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start), crc)
    if summary_crc != 0 and crc != summary_crc:
        raise _Damage("summary CRC mismatch")


def _is_flight_log(path: Path) -> bool:
    """Whether ``path`` is a whole MCAP file holding a ``robowing.flight`` metadata record (the
    flight log, ``robowing.flight.log``, which this reader does not read): named as such,
    never as a damaged sweep file. Read through the ``mcap`` library's summary; a file it
    cannot read is not one."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            return any(m.name == "robowing.flight" for m in make_reader(f).iter_metadata())
    except Exception:  # noqa: BLE001 — damaged, not MCAP: a damaged sweep file, as before
        return False


def read_sweep(
    path: str | os.PathLike,
    *,
    runs: Iterable[str] | None = None,
    channels: Iterable[str] | None = None,
    recover: bool = False,
) -> Sweep:
    """Read a sweep file: its metadata and its runs as :class:`RunRecord` with numpy arrays.

    ``runs`` selects run ids (default all); ``channels`` selects channel names (default all;
    ``()`` reads conditions, summaries and time bases only). A damaged or truncated file raises
    :class:`LogError` with one line naming the file and how many runs can be recovered, unless
    ``recover=True``, which returns those runs with ``complete=False``.
    """
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such sweep file")
    want_runs = set(runs) if runs is not None else None
    want_channels = set(channels) if channels is not None else None
    scan = _scan(path, want_runs, want_channels)
    meta, damage = scan.meta, scan.damage
    if meta is None and damage is None:
        damage = "no robowing.sweep metadata"
    if meta is None and _is_flight_log(path):
        raise LogError(f"{path}: a flight log (written by robowing flight), not a sweep file; give a file written by robowing sweep")
    if damage is not None:
        n_total = len(meta.get("run_ids", [])) if meta else 0
        total = f"{n_total}" if n_total else "?"
        msg = f"{path}: damaged sweep file ({damage}); {len(scan.intact)} of {total} runs recoverable"
        if not recover or meta is None:
            hint = f" with: robowing recover {path} --out {recovered_name(path)}" if meta is not None and scan.intact else ""
            raise LogError(msg + hint)
        return Sweep(path=path, metadata=meta, runs=scan.records, run_info=scan.infos, complete=False, damage=msg)
    if want_runs is not None:
        missing = sorted(want_runs - set(scan.infos))
        if missing:
            raise LogError(f"{path}: no run {missing[0]!r} in this sweep")
    return Sweep(path=path, metadata=meta, runs=scan.records, run_info=scan.infos)


def as_recorded(record: RunRecord, info: Mapping[str, Any]) -> RunRecord:
    """``record`` as read (arrays in their stored dtype) with each channel back in the dtype the
    run gave it (``info``: its ``Sweep.run_info`` entry, whose channel list names it). The stored
    values are exact in that dtype, so writing the result again gives the bytes it was read
    from (the sweep's merge of an old part, ``robowing recover``)."""
    dtypes = {c["name"]: c["dtype"] for c in info["channels"] if "dtype" in c}
    channels = {k: np.asarray(v, dtype=dtypes.get(k, v.dtype)) for k, v in record.channels.items()}
    return dataclasses.replace(record, channels=channels)


def recovered_name(path: str | os.PathLike) -> Path:
    """``<stem>-recovered.mcap`` beside ``path``: the default output of ``robowing recover``."""
    path = Path(path)
    return path.with_name(f"{path.stem}-recovered{path.suffix or '.mcap'}")


def read_run(path: str | os.PathLike, run_id: str, *, channels: Iterable[str] | None = None) -> RunRecord:
    """One run of a sweep file (see :func:`read_sweep`)."""
    return read_sweep(path, runs=[run_id], channels=channels).runs[0]
