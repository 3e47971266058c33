"""The sweep log's writer: ``SweepWriter`` (run by run, to any binary stream) and ``write_sweep``.

The layout it writes is described in ``experiments.log``. The per-message MCAP records and
the protobuf wire format of the messages are laid out here with numpy, whole arrays at a time,
and the ``mcap`` package's record classes write every other record:
``mcap.writer.Writer.add_message`` costs ~4 µs a message, ~2 s for the paper's ~5·10⁵ viewer
samples alone.
"""

from __future__ import annotations

import functools
import os
import struct
import tempfile
import zlib
from array import array
from pathlib import Path
from typing import Any, BinaryIO, Iterable, Iterator, Mapping

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import DataEnd, Footer, Header, Metadata, MetadataIndex, Schema, SummaryOffset

from robowing.experiments.log.layout import (
    LogError, FORMAT, MAGIC, MAX_CHANNEL_ID, MEASURED_CHANNEL, MESSAGE_HEADER, PLOT_CHANNELS, PLOT_MEANS, RUN_METADATA,
    CRC_KEY, calibrated_values, channel_units, encode_map, entries_crc, library_name, plot_topic, quantised_values, software_versions,
    stored_dtype, summed_prediction, summed_residual, times_ns, to_json,
)  # fmt: skip
from robowing.experiments.log.display import TOLERANCE, check_viewer_rate, display_rows, display_step
from robowing.experiments.output_files import atomic_output
from robowing.experiments.log import foxglove
from robowing.experiments.log.scene import run_scene
from robowing.experiments.log.schemas import ARRAY_BATCH, AXIS_SAMPLE, VECTOR_SAMPLE, encode_batch, file_descriptor_set, pack_smallest
from robowing.experiments.record import RunRecord
from robowing.kinematics.config import InputError

__all__ = ["SweepWriter", "write_sweep", "PartMismatch", "BATCH_BYTES", "CHUNK_BYTES"]

#: Target sizes: a batch message of array rows, and a chunk's uncompressed records.
BATCH_BYTES = 256 * 1024
CHUNK_BYTES = 1024 * 1024
#: Summary records kept in memory up to this size, then in a temporary file.
SPOOL_BYTES = 4 * 1024 * 1024
_SPOOLED = (Opcode.CHANNEL, Opcode.CHUNK_INDEX, Opcode.METADATA_INDEX)

#: One MCAP message record carrying one ``AxisSample`` or ``Vector3Sample`` (fields 1-4, all
#: doubles, every field written so that the layout is fixed).
_SAMPLE_RECORD = np.dtype(
    [
        ("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
        ("log_time", "<u8"), ("publish_time", "<u8"),
        ("k1", "u1"), ("t_s", "<f8"), ("k2", "u1"), ("v0", "<f8"),
        ("k3", "u1"), ("v1", "<f8"), ("k4", "u1"), ("v2", "<f8"),
    ]
)  # fmt: skip


def _sample_records(channel_id: int, rows: np.ndarray, t_s: np.ndarray, xyz: np.ndarray, times_ns: np.ndarray) -> np.ndarray:
    """Message records of samples ``rows`` (their sequence numbers) at ``t_s``, values ``xyz`` (n, 3)."""
    rec = np.empty(len(t_s), dtype=_SAMPLE_RECORD)
    rec["opcode"] = Opcode.MESSAGE
    rec["length"] = _SAMPLE_RECORD.itemsize - 9
    rec["channel"] = channel_id
    rec["sequence"] = rows
    rec["log_time"] = rec["publish_time"] = times_ns
    rec["t_s"] = t_s
    for k in range(4):
        rec[f"k{k + 1}"] = ((k + 1) << 3) | 1  # field k+1, wire type 1 (64-bit)
    for k in range(3):
        rec[f"v{k}"] = xyz[:, k]
    return rec


def _message_record(channel_id: int, sequence: int, time_ns: int, data: bytes) -> bytes:
    return struct.pack("<BQHIQQ", Opcode.MESSAGE, MESSAGE_HEADER + len(data), channel_id, sequence, time_ns, time_ns) + data


def _variable_records(channel_id: int, t_ns: np.ndarray, data: bytes, lengths: np.ndarray) -> tuple[bytes, np.ndarray]:
    """Message records of messages ``data`` (concatenated, ``lengths`` bytes each) at ``t_ns``,
    sequence numbers 0, 1, …: (records, each record's offset within them)."""
    m = len(lengths)
    head = np.empty(m, dtype=[("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")])
    head["opcode"], head["length"], head["channel"] = Opcode.MESSAGE, MESSAGE_HEADER + lengths, channel_id
    head["sequence"], head["log_time"], head["publish_time"] = np.arange(m), t_ns, t_ns
    width = int(lengths.max()) if m else 0
    body = np.zeros((m, width), dtype=np.uint8)
    valid = np.arange(width)[None, :] < lengths[:, None]
    body[valid] = np.frombuffer(data, dtype=np.uint8)
    blocks = np.concatenate([head.view(np.uint8).reshape(m, head.itemsize), body], axis=1)
    keep = np.concatenate([np.ones((m, head.itemsize), bool), valid], axis=1)
    sizes = head.itemsize + np.asarray(lengths, dtype=np.int64)
    return blocks[keep].tobytes(), np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.uint64)


def _message_index(channel_id: int, times_ns: np.ndarray, offsets: np.ndarray) -> bytes:
    entries = np.empty((len(times_ns), 2), dtype="<u8")
    entries[:, 0], entries[:, 1] = times_ns, offsets
    body = struct.pack("<HI", channel_id, entries.nbytes) + entries.tobytes()
    return struct.pack("<BQ", Opcode.MESSAGE_INDEX, len(body)) + body




#: Rows of a batch the packing is chosen on (see :func:`_packed_batch`).
_CHOICE_ROWS = 128


def _packed_batch(first_row: int, rows: np.ndarray, t0_s: float, stored: str) -> bytes:
    """The batch packed the way (``log.schemas.FILTERS``) whose values need the fewest bits on
    :data:`_CHOICE_ROWS` rows from its middle (the start is the wing at rest):
    ``log.schemas.pack_smallest``. The first difference suits the filtered measurement, the
    second and third the smoother signals (the true wrenches, the kinematics), and the gauges'
    noise wants few."""
    if stored == "bool":
        return encode_batch(first_row, rows, t0_s, stored)
    best, packed = pack_smallest(rows, stored, _CHOICE_ROWS)
    return encode_batch(first_row, rows, t0_s, stored, best, packed)


def _chunk_head(t0: int, t1: int, uncompressed_size: int, uncompressed_crc: int, compressed_size: int) -> bytes:
    """An MCAP zstd chunk record up to its compressed records (opcode, length, times, sizes, CRC,
    compression, the records' length), as ``mcap.records.Chunk.write`` lays it out (tested byte
    for byte): the compressed bytes are written after it, never copied into a record buffer."""
    body = struct.pack("<QQQII", t0, t1, uncompressed_size, uncompressed_crc, 4) + b"zstd" + struct.pack("<Q", compressed_size)
    return struct.pack("<BQ", Opcode.CHUNK, len(body) + compressed_size) + body


def _chunk_index_record(t0, t1, start, chunk_length, offsets: Mapping[int, int], index_length, compressed_size, uncompressed_size) -> bytes:
    """An MCAP chunk index record (zstd), as ``mcap.records.ChunkIndex.write`` lays it out
    (tested byte for byte), the message-index offsets in ``offsets``' order."""
    entries = np.empty(len(offsets), dtype=[("id", "<u2"), ("offset", "<u8")])
    entries["id"], entries["offset"] = list(offsets.keys()), list(offsets.values())
    body = (
        struct.pack("<QQQQI", t0, t1, start, chunk_length, entries.nbytes) + entries.tobytes()
        + struct.pack("<QI", index_length, 4) + b"zstd" + struct.pack("<QQ", compressed_size, uncompressed_size)
    )  # fmt: skip
    return struct.pack("<BQ", Opcode.CHUNK_INDEX, len(body)) + body


@functools.lru_cache(maxsize=16384)
def _text(x: str) -> bytes:
    """An MCAP string: its UTF-8 length (u32) and bytes (cached: the keys and most values of the
    channels' metadata are the same in every run)."""
    b = x.encode()
    return struct.pack("<I", len(b)) + b


def _channel_record(cid: int, schema_id: int, topic: str, metadata: Mapping[str, str]) -> bytes:
    """An MCAP channel record (opcode, length, body) with ``metadata`` in key order, laid out
    with ``struct`` as ``mcap.records.Channel.write`` lays it out (tested byte for byte)."""
    meta = b"".join([_text(k) + _text(v) for k, v in sorted(metadata.items())])
    body = struct.pack("<HH", cid, schema_id) + _text(topic) + _text("protobuf") + struct.pack("<I", len(meta)) + meta
    return struct.pack("<BQ", Opcode.CHANNEL, len(body)) + body


@functools.lru_cache(maxsize=1024)
def _shape_json(shape: tuple[int, ...]) -> str:
    return to_json(list(shape))


def _plan_encodings(record: RunRecord, arrays: Mapping[str, np.ndarray], stored: dict[str, str]) -> tuple[dict, dict]:
    """(channel -> integer codes to store, channel -> its metadata entries) for the channels
    ``record.encodings`` lets the file keep compactly; each only where it gives back exactly the
    value the channel would otherwise store (float32), else the channel is stored as before.
    Calibrated channels (no entry in the codes: nothing stored) are recomputed on read."""
    codes, meta, exact64 = {}, {}, {}
    for name, enc in record.encodings.items():
        arr = arrays.get(name)
        q = enc.get("quantum")
        if arr is None or q is None or stored.get(name) != "float32" or not (isinstance(q, float) and q > 0):
            continue
        c = np.round(np.asarray(arr, dtype=np.float64) / q)
        if not np.all(np.abs(c) < 2**31 - 1):
            continue
        values = quantised_values(c, q)
        if np.array_equal(values.astype(np.float32), np.asarray(arr).astype(np.float32)):
            codes[name] = c.astype(np.int32)
            meta[name] = {"quantum": repr(q)}
            exact64[name] = values
    for name, enc in record.encodings.items():
        arr, src = arrays.get(name), enc.get("calibrated_from")
        if arr is None or src not in arrays or stored.get(name) != "float32" or stored.get(src) != "float32":
            continue
        source = exact64.get(src, np.asarray(arrays[src]).astype(np.float32).astype(np.float64))
        try:
            values = calibrated_values(source, enc["bias"], enc["matrix"])
        except (KeyError, ValueError, TypeError):
            continue
        if values.shape == arr.shape and np.array_equal(values.astype(np.float32), np.asarray(arr).astype(np.float32)):
            meta[name] = {"calibrated_from": src, "bias_json": to_json(enc["bias"]), "matrix_json": to_json(enc["matrix"])}
    for name, enc in record.encodings.items():
        arr, terms = arrays.get(name), enc.get("sum_of")
        if arr is None or stored.get(name) != "float32" or not _plain_terms(terms, arrays, stored, record.encodings, meta, arr.shape):
            continue
        prediction = summed_prediction(arrays, terms)
        codes[name] = summed_residual(np.asarray(arr).astype(np.float32), prediction)  # exact whatever the sum gives
        meta[name] = {"sum_of_json": to_json(terms)}
    return codes, meta


def _plain_terms(terms, arrays, stored, encodings, planned, shape) -> bool:
    """Whether ``terms`` (``[[channel, columns], ...]``) name float32 channels stored as their
    values (no encoding of their own) whose columns give ``shape``."""
    try:
        terms = [(str(n), [int(c) for c in cols]) for n, cols in terms]
    except (TypeError, ValueError):
        return False
    if not terms:
        return False
    for n, cols in terms:
        src = arrays.get(n)
        if src is None or stored.get(n) != "float32" or n in planned or "sum_of" in encodings.get(n, {}) or src.ndim != 2:
            return False
        if src.shape[0] != shape[0] or len(shape) != 2 or len(cols) != shape[1] or not all(0 <= c < src.shape[1] for c in cols):
            return False
    return True


class PartMismatch(ValueError):
    """A part that :meth:`SweepWriter.copy_run` cannot copy as it is (see there)."""


def _part_records(part: memoryview) -> list[tuple[int, memoryview]]:
    """(opcode, raw record) of a one-run sweep file's run: every data-section record after its
    ``robowing.sweep`` metadata record, the data-section CRC checked."""
    if bytes(part[: len(MAGIC)]) != MAGIC:
        raise LogError("part: not an MCAP file (bad magic)")
    crc = zlib.crc32(part[: len(MAGIC)])
    at, out, started = len(MAGIC), [], False
    while True:
        if at + 9 > len(part):
            raise LogError("part: truncated before its data end")
        opcode, length = struct.unpack_from("<BQ", part, at)
        if length > len(part) - at - 9:
            raise LogError(f"part: the record at byte {at} runs past the end")
        raw = part[at : at + 9 + length]
        at += 9 + length
        if opcode == Opcode.DATA_END:
            (expected,) = struct.unpack_from("<I", raw, 9)
            if expected != crc:
                raise LogError("part: data section CRC mismatch")
            return out
        crc = zlib.crc32(raw, crc)
        if started:
            out.append((opcode, raw))
        elif opcode == Opcode.METADATA and _metadata_name(raw) == "robowing.sweep":
            started = True


def _metadata_name(raw: memoryview) -> str:
    (n,) = struct.unpack_from("<I", raw, 9)
    return bytes(raw[13 : 13 + n]).decode()


#: zstd level of every chunk (the reader accepts any).
ZSTD_LEVEL = 1


class SweepWriter:
    """Writes a sweep file run by run: ``SweepWriter(stream, metadata)``, ``add_run`` per run in
    protocol order, then ``finish()``. Memory holds one run and the indexes, never the sweep.

    ``stream`` is a binary file object opened for writing (the caller makes the file appear
    atomically: see :func:`write_sweep`). ``metadata`` is a JSON-able mapping stored as the
    ``robowing.sweep`` metadata record (strings as they are, other values as JSON); the keys
    ``format`` and ``software`` are filled in. The output depends on nothing but the arguments:
    no wall-clock time, no host name — the same runs give the same bytes.
    """

    def __init__(self, stream: BinaryIO, metadata: Mapping[str, Any]):
        self._out = stream
        # The viewer copies' rate (log.display), part of the sweep's metadata so that a part,
        # a resumed sweep and a recovered file write the copies as the sweep did.
        self._viewer_rate = check_viewer_rate(metadata.get("viewer_rate", "auto"))
        # Level 1, not the default 3: measured on the default sweep's chunks, 40 % less time for 5 %
        # more bytes (0.59 vs 0.56 of the raw size); compression was the largest part of writing
        # a run. One compressor per writer (not thread-safe).
        self._zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        self._pos = 0
        self._crc = 0
        fds = file_descriptor_set()
        self._schemas = [Schema(id=i, name=name, encoding="protobuf", data=fds) for i, name in enumerate((ARRAY_BATCH, AXIS_SAMPLE, VECTOR_SAMPLE), 1)]
        # Foxglove's 3-D schemas, each with its own descriptor set (Foxglove knows them by name).
        for name in (foxglove.FRAME_TRANSFORM, foxglove.SCENE_UPDATE):
            self._schemas.append(Schema(id=len(self._schemas) + 1, name=name, encoding="protobuf", data=foxglove.file_descriptor_set(name)))
        self._schema_ids = {s.name: s.id for s in self._schemas}
        # The summary's channel, chunk-index and metadata-index records, kept as the bytes they
        # will be, in temporary files once they pass SPOOL_BYTES: ~20 kB a run of 52 channels
        # that would otherwise stay in memory until finish().
        self._summary = {op: tempfile.SpooledTemporaryFile(max_size=SPOOL_BYTES) for op in _SPOOLED}
        self._counts = {op: 0 for op in _SPOOLED}
        self._message_counts = array("Q")  # per channel id - 1 (0 for ids not used)
        self._last_channel_id = 0
        self._end_time = 0
        self._run_crc = 0
        self._run_ids: set[str] = set()
        self._finished = False
        self._write(MAGIC)
        rb = RecordBuilder()
        Header(profile="", library=library_name()).write(rb)
        for s in self._schemas:
            s.write(rb)
        self._write(rb.end())
        meta = dict(metadata)
        meta["format"] = FORMAT
        meta["viewer_rate"] = self._viewer_rate
        meta.setdefault("software", software_versions())
        self._metadata("robowing.sweep", meta)

    # -- low level ------------------------------------------------------------------------
    def _write(self, data: bytes) -> None:
        self._out.write(data)
        self._pos += len(data)
        self._crc = zlib.crc32(data, self._crc)

    def _metadata(self, name: str, values: Mapping[str, Any], crc: int = 0) -> None:
        """A metadata record ending in its CRC entry (``crc``: what it continues)."""
        entries = encode_map(values)
        entries[CRC_KEY] = entries_crc(entries, crc)
        rb = RecordBuilder()
        Metadata(name=name, metadata=dict(sorted(entries.items()))).write(rb)
        data = rb.end()
        self._summary_record(Opcode.METADATA_INDEX, MetadataIndex(offset=self._pos, length=len(data), name=name))
        self._write(data)

    def _summary_record(self, opcode: int, record) -> None:
        rb = RecordBuilder()
        record.write(rb)
        self._summary[opcode].write(rb.end())
        self._counts[opcode] += 1

    @property
    def last_channel_id(self) -> int:
        """The highest channel id written so far (0 before the first channel)."""
        return self._last_channel_id

    def _channel(self, topic: str, schema_id: int, metadata: Mapping[str, str]) -> int:
        cid = self._last_channel_id + 1
        if cid > MAX_CHANNEL_ID:
            raise InputError(f"sweep log: more than {MAX_CHANNEL_ID} channels; split the protocol into several files")
        self._channel_record(cid, _channel_record(cid, schema_id, topic, metadata))
        return cid

    def _channel_record(self, cid: int, data) -> None:
        """Write channel record ``data`` (opcode, length and body) of id ``cid``."""
        self._summary[Opcode.CHANNEL].write(data)  # the summary repeats the record as written
        self._counts[Opcode.CHANNEL] += 1
        self._message_counts.extend([0] * (cid - len(self._message_counts)))
        self._last_channel_id = cid
        self._run_crc = zlib.crc32(data, self._run_crc)
        self._write(data)

    def _skip_channel_ids(self, first_channel_id: int | None) -> None:
        """Start the next run's channel ids at ``first_channel_id`` (None: right after the last)."""
        if first_channel_id is None:
            return
        if not self._last_channel_id < first_channel_id <= MAX_CHANNEL_ID:
            raise ValueError(f"first_channel_id = {first_channel_id}: must be above {self._last_channel_id} (the last id used) and at most {MAX_CHANNEL_ID}")
        self._last_channel_id = first_channel_id - 1

    def _chunk(self, parts: list[tuple[int, bytes, np.ndarray, np.ndarray]]) -> None:
        """Write one chunk from (channel, records bytes, log times, offsets within those bytes)."""
        payload, indexes, base = [], [], 0
        times = []
        for cid, data, t_ns, offsets in parts:
            payload.append(data)
            indexes.append((cid, t_ns, offsets + base))
            times.append(t_ns)
            base += len(data)
            self._message_counts[cid - 1] += len(t_ns)
        records = b"".join(payload)
        all_t = np.concatenate(times)
        t0, t1 = int(all_t.min()), int(all_t.max())
        self._end_time = max(self._end_time, t1)
        compressed = self._zstd.compress(records)
        chunk = _chunk_head(t0, t1, len(records), zlib.crc32(records), len(compressed))
        start = self._pos
        self._write(chunk)
        self._write(compressed)
        chunk_length = len(chunk) + len(compressed)
        index_start = self._pos
        offsets = {}
        blobs = []
        at = index_start
        for cid, t_ns, offs in indexes:
            blob = _message_index(cid, t_ns, offs)
            offsets[cid] = at
            at += len(blob)
            blobs.append(blob)
        self._write(b"".join(blobs))
        self._chunk_index(t0, t1, start, chunk_length, offsets, self._pos - index_start, len(compressed), len(records))

    def _chunk_index(self, t0, t1, start, chunk_length, offsets, index_length, compressed_size, uncompressed_size) -> None:
        self._summary[Opcode.CHUNK_INDEX].write(_chunk_index_record(t0, t1, start, chunk_length, offsets, index_length, compressed_size, uncompressed_size))
        self._counts[Opcode.CHUNK_INDEX] += 1

    # -- runs -----------------------------------------------------------------------------
    def copy_run(self, part) -> str:
        """Append the one run of ``part`` (the bytes of a one-run sweep file, as a sweep's
        worker encodes it with :meth:`add_run`) as it is: its channel records, compressed
        chunks, message indexes and closing record are copied byte for byte, and only the
        summary's offsets are computed anew. The result is the file :meth:`add_run` of the
        decoded run would write, without decoding or compressing anything again.

        The part's data-section CRC is checked first (:class:`LogError` if it fails). A part
        whose channel ids do not follow this file's (it was encoded without the
        ``first_channel_id`` it needs here) raises :class:`PartMismatch` before anything is
        written: decode it and :meth:`add_run` it instead. Returns the run id.
        """
        if self._finished:
            raise RuntimeError("SweepWriter: copy_run after finish")
        records = _part_records(memoryview(part))
        run_id, ids, after_chunk = None, set(), False
        last = self._last_channel_id
        for opcode, raw in records:  # all checks before anything is written
            if opcode == Opcode.CHANNEL:
                cid = struct.unpack_from("<H", raw, 9)[0]
                if cid <= last:
                    raise PartMismatch(f"channel id {cid} does not follow {last}")
                last = cid
                ids.add(cid)
            elif opcode == Opcode.MESSAGE_INDEX:
                if not after_chunk or struct.unpack_from("<H", raw, 9)[0] not in ids:
                    raise PartMismatch("a message index without its chunk or channel")
            elif opcode == Opcode.METADATA and run_id is None:
                name = _metadata_name(raw)
                if name.startswith(RUN_METADATA):
                    run_id = name[len(RUN_METADATA) :]
            elif opcode not in (Opcode.CHUNK, Opcode.METADATA):
                raise PartMismatch(f"unexpected record (opcode {opcode:#x}) in a run")
            after_chunk = opcode in (Opcode.CHUNK, Opcode.MESSAGE_INDEX)
        if run_id is None or run_id in self._run_ids or records[-1][0] != Opcode.METADATA:
            raise PartMismatch(f"run {run_id!r}: no closing record, or already in the file")
        self._run_ids.add(run_id)
        self._run_crc = 0
        i = 0
        while i < len(records):
            opcode, raw = records[i]
            i += 1
            if opcode == Opcode.CHANNEL:
                self._channel_record(struct.unpack_from("<H", raw, 9)[0], raw)
            elif opcode == Opcode.METADATA:
                self._summary_record(Opcode.METADATA_INDEX, MetadataIndex(offset=self._pos, length=len(raw), name=_metadata_name(raw)))
                self._write(raw)
            elif opcode == Opcode.CHUNK:
                start = self._pos
                self._write(raw)
                index_start = self._pos
                offsets = {}
                while i < len(records) and records[i][0] == Opcode.MESSAGE_INDEX:
                    index = records[i][1]
                    cid, entries_bytes = struct.unpack_from("<HI", index, 9)
                    offsets[cid] = self._pos
                    self._message_counts[cid - 1] += entries_bytes // 16
                    self._write(index)
                    i += 1
                t0, t1, uncompressed_size, _crc, n = struct.unpack_from("<QQQII", raw, 9)
                (compressed_size,) = struct.unpack_from("<Q", raw, 9 + 32 + n)
                self._end_time = max(self._end_time, t1)
                self._chunk_index(t0, t1, start, len(raw), offsets, self._pos - index_start, compressed_size, uncompressed_size)
        return run_id

    def add_run(self, record: RunRecord, *, index: int, seed: Mapping[str, Any] | None = None, first_channel_id: int | None = None) -> None:
        """Append one run: its array channels, its viewer channels and its closing record.

        ``index`` is the run's position in the protocol; ``seed`` (JSON-able, e.g. the
        ``SeedSequence`` entropy and spawn key) is stored with it. ``first_channel_id``: the
        id of the run's first channel (default: right after the previous run's last), so that
        a run encoded on its own (a sweep's part) carries the ids it will have in the merged
        file and :meth:`copy_run` can copy its compressed chunks as they are.
        """
        if self._finished:
            raise RuntimeError("SweepWriter: add_run after finish")
        run_id = record.run_id
        if not run_id or "/" in run_id or run_id in self._run_ids:
            raise InputError(f"run_id = {run_id!r}: must be non-empty, unique in the sweep and contain no '/'")
        if "t_s" in record.channels:
            raise InputError(f"run {run_id}: 't_s' is the time base and cannot also be a channel")
        t_s = np.asarray(record.t_s, dtype=np.float64)
        if t_s.ndim != 1 or len(t_s) == 0 or not np.all(np.isfinite(t_s)) or t_s[0] < 0:
            raise InputError(f"run {run_id}: t_s must be a non-empty 1-D array of finite times >= 0 s")
        times = times_ns(t_s)
        arrays = {"t_s": t_s, **{k: np.asarray(v) for k, v in record.channels.items()}}
        stored_dtypes = {name: stored_dtype(name, arr) for name, arr in arrays.items()}  # refuse before writing
        codes, encoded_meta = _plan_encodings(record, arrays, stored_dtypes)
        self._skip_channel_ids(first_channel_id)
        self._run_ids.add(run_id)
        self._run_crc = 0  # over the run's channel records, then its closing entries

        listing, bulk = [], []
        for name, arr in arrays.items():
            stored = stored_dtypes[name]
            extra = encoded_meta.get(name, {})
            wire = "int32" if name in codes else stored  # ADC codes or a sum's residual on the wire; the reader returns float32
            meta = {
                "run_id": run_id, "channel": name, "role": "time" if name == "t_s" else "array",
                "dtype": arr.dtype.name, "stored_dtype": wire, "shape": _shape_json(arr.shape),
            } | channel_units(name, arr.shape) | extra  # fmt: skip
            cid = self._channel(f"/{run_id}/{name}", 1, meta)
            entry = {"name": name, "topic": f"/{run_id}/{name}", "dtype": arr.dtype.name, "stored_dtype": wire, "shape": list(arr.shape)}
            if "quantum" in extra:
                entry["encoding"] = "quantised"
            elif "calibrated_from" in extra:
                entry["encoding"] = "calibrated"
            elif "sum_of_json" in extra:
                entry["encoding"] = "summed"
            listing.append(entry)
            if "calibrated_from" not in extra:  # a calibrated channel has no messages: recomputed on read
                bulk.append((cid, name, codes.get(name, arr), wire))
        plots = []  # (channel id, sample rows, values (n, 3) in the viewer's unit)
        all_rows = np.arange(len(t_s), dtype=np.uint32)
        measured = arrays.get(MEASURED_CHANNEL)
        ends: list[int] = []
        sources = [(name, arrays.get(name), all_rows, spec) for name, spec in PLOT_CHANNELS.items()]
        if measured is not None and measured.dtype == bool and measured.shape == t_s.shape and measured.any():
            # A level line is its two ends: the first and the last measured sample (a plot draws
            # the line between them; a message per sample cost ~3 MB of the default sweep).
            rows = all_rows[measured][[0, -1]]
            ends = [int(r) for r in rows]
            for key, spec in PLOT_MEANS.items():
                mean = np.asarray(record.summary.get(key, ()), dtype=float)
                if mean.shape == (3,):
                    sources.append((f"pair/{key}", np.broadcast_to(mean, (len(rows), 3)), rows, spec))
        freq = record.condition.get("freq_hz") if isinstance(record.condition, Mapping) else None
        step = display_step(t_s, self._viewer_rate, freq if isinstance(freq, (int, float)) and not isinstance(freq, bool) else None)
        for name, values, rows, (kind, scale, unit) in sources:
            if values is None or values.shape != (len(rows), 3):
                continue
            topic = plot_topic(run_id, name, unit)
            fields = ("roll", "pitch", "yaw") if kind == "axis" else ("x", "y", "z")
            meta = {"run_id": run_id, "channel": name, "role": "plot", "unit": unit, "scale": repr(scale), "units": ",".join(f"{f}:{unit}" for f in fields),
                    "frame": "stroke plane S (docs/frames.md)"}  # fmt: skip
            # The values the array channels store (float32), scaled: what the viewer shows is
            # what the reader returns, and the unused low bits of the doubles compress away.
            xyz = np.asarray(values, dtype=np.float32).astype(np.float64) * scale
            if rows is all_rows:  # an instantaneous copy: at the display rate (log.display)
                meta |= {"display_step": str(step), "display_tolerance": repr(TOLERANCE), "viewer_rate": str(self._viewer_rate)}
                if step > 1:
                    rows = display_rows(t_s, xyz, step, ends).astype(np.uint32)
                    xyz = xyz[rows]
            cid = self._channel(topic, 2 if kind == "axis" else 3, meta)
            listing.append({"name": name, "topic": topic, "role": "plot", "unit": unit})
            plots.append((cid, rows, xyz))

        # Array channels: batches of rows, packed into chunks in channel order.
        parts, size = [], 0
        for cid, name, arr, stored in bulk:
            row_bytes = max(1, int(np.prod(arr.shape[1:], dtype=np.int64)) * np.dtype(stored).itemsize)
            step = max(1, BATCH_BYTES // row_bytes)
            blobs, t_list, off_list, at = [], [], [], 0
            for seq, r0 in enumerate(range(0, len(arr), step)):
                t_ns = int(times[r0])
                msg = _message_record(cid, seq, t_ns, _packed_batch(r0, arr[r0 : r0 + step], float(t_s[r0]), stored))
                blobs.append(msg)
                t_list.append(t_ns)
                off_list.append(at)
                at += len(msg)
            parts.append((cid, b"".join(blobs), np.array(t_list, dtype=np.uint64), np.array(off_list, dtype=np.uint64)))
            size += at
            if size >= CHUNK_BYTES:
                self._chunk(parts)
                parts, size = [], 0
        if parts:
            self._chunk(parts)
        # Viewer channels: one AxisSample per sample, chunks of whole records.
        per_chunk = max(1, CHUNK_BYTES // _SAMPLE_RECORD.itemsize)
        for cid, rows, xyz in plots:
            rec = _sample_records(cid, rows, t_s[rows], xyz, times[rows])
            for r0 in range(0, len(rec), per_chunk):
                block = rec[r0 : r0 + per_chunk]
                offsets = np.arange(len(block), dtype=np.uint64) * np.uint64(_SAMPLE_RECORD.itemsize)
                self._chunk([(cid, block.tobytes(), block["log_time"].copy(), offsets)])

        # The 3-D scene for Foxglove (log.scene), after the viewer copies, chunks of whole records.
        for sc in run_scene(run_id, t_s, arrays, record.condition):
            cid = self._channel(sc.topic, self._schema_ids[sc.schema], sc.metadata | {"schema": sc.schema})
            listing.append({"name": sc.topic.rsplit("/", 2)[-2] + "/" + sc.topic.rsplit("/", 1)[-1], "topic": sc.topic, "role": "scene", "schema": sc.schema})
            records, offsets = _variable_records(cid, sc.t_ns, sc.data, sc.lengths)
            ends = np.append(offsets[1:], len(records)).astype(np.int64)
            at = 0
            while at < len(sc.lengths):  # split into chunks of about CHUNK_BYTES
                stop = int(np.searchsorted(ends, int(offsets[at]) + CHUNK_BYTES, side="right"))
                stop = max(stop, at + 1)
                lo, hi = int(offsets[at]), int(ends[stop - 1])
                self._chunk([(cid, records[lo:hi], sc.t_ns[at:stop].astype(np.uint64), offsets[at:stop] - np.uint64(lo))])
                at = stop

        self._metadata(
            f"{RUN_METADATA}{run_id}",
            {
                "run_id": run_id, "index": int(index), "condition": record.condition, "summary": record.summary,
                "seed": dict(seed) if seed is not None else None, "channels": listing,
            },
            self._run_crc,
        )  # fmt: skip

    @staticmethod
    def _records(records) -> bytes:
        rb = RecordBuilder()
        for r in records:
            r.write(rb)
        return rb.end()

    def _spooled(self, opcode: int) -> Iterator[bytes]:
        """The summary records kept for ``opcode``, in blocks; the temporary file goes."""
        f = self._summary[opcode]
        f.seek(0)
        while block := f.read(CHUNK_BYTES):
            yield block
        f.close()

    def _statistics(self) -> bytes:
        """The statistics record (``mcap.records.Statistics``' layout), the per-channel message
        counts packed with numpy instead of a dict of up to 65 535 entries."""
        counts = np.frombuffer(self._message_counts, dtype=np.uint64) if len(self._message_counts) else np.zeros(0, np.uint64)
        have = np.flatnonzero(counts)
        entries = np.empty(len(have), dtype=[("id", "<u2"), ("n", "<u8")])
        entries["id"], entries["n"] = have + 1, counts[have]
        body = struct.pack(
            "<QHIIIIQQI", int(counts.sum()), len(self._schemas), self._counts[Opcode.CHANNEL], 0, self._counts[Opcode.METADATA_INDEX],
            self._counts[Opcode.CHUNK_INDEX], 0, self._end_time, entries.nbytes,
        ) + entries.tobytes()  # fmt: skip
        return struct.pack("<BQ", Opcode.STATISTICS, len(body)) + body

    def finish(self) -> None:
        """Write the data end, the summary section and the footer (not closing the stream)."""
        if self._finished:
            return
        self._finished = True
        rb = RecordBuilder()
        DataEnd(data_section_crc=self._crc).write(rb)
        self._write(rb.end())
        summary_start = self._pos
        crc = 0  # of the summary section, then the footer's start
        offsets = RecordBuilder()
        for opcode, pieces in (
            (Opcode.SCHEMA, [self._records(self._schemas)]),
            (Opcode.CHANNEL, self._spooled(Opcode.CHANNEL)),
            (Opcode.STATISTICS, [self._statistics()]),
            (Opcode.CHUNK_INDEX, self._spooled(Opcode.CHUNK_INDEX)),
            (Opcode.METADATA_INDEX, self._spooled(Opcode.METADATA_INDEX)),
        ):
            group_start = self._pos
            for data in pieces:
                crc = zlib.crc32(data, crc)
                self._write(data)
            if self._pos > group_start:
                SummaryOffset(group_opcode=opcode, group_start=group_start, group_length=self._pos - group_start).write(offsets)
        summary_offset_start = self._pos
        data = offsets.end()
        crc = zlib.crc32(data, crc)
        self._write(data)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start), crc)
        b = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(b)
        self._write(b.end() + MAGIC)
        self._out.flush()


def write_sweep(
    path: str | os.PathLike,
    records: Iterable[RunRecord],
    metadata: Mapping[str, Any],
    seeds: Iterable | None = None,
    indexes: Iterable[int] | None = None,
) -> Path:
    """Write ``records`` (in order) to ``path`` atomically (``experiments.output_files.atomic_output``,
    fsynced before the rename). ``seeds``, if given, holds one JSON-able seed description per record;
    ``indexes`` their positions in the protocol (default 0, 1, ...)."""
    path = Path(path)
    seeds = list(seeds) if seeds is not None else None
    indexes = list(indexes) if indexes is not None else None
    with atomic_output(path) as tmp:  # a full disk: one line, no half file
        with open(tmp, "wb") as f:
            w = SweepWriter(f, metadata)
            for i, rec in enumerate(records):
                w.add_run(rec, index=i if indexes is None else indexes[i], seed=None if seeds is None else seeds[i])
            w.finish()
            f.flush()
            os.fsync(f.fileno())
    return path

