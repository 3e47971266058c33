"""The sweep log's message schemas: three protobuf messages built at run time, and their wire format.

``robowing.log.ArrayBatch`` carries a batch of rows of one array channel;
``robowing.log.AxisSample`` and ``robowing.log.Vector3Sample`` one roll/pitch/yaw or x/y/z sample
for viewers. The schemas are built here as one ``FileDescriptorSet`` (no ``.proto`` file, no
protoc step) and registered in every sweep file with encoding ``"protobuf"``, which Foxglove and
rerun both decode. ``ArrayBatch`` is encoded and decoded here with numpy, whole arrays at a time
(the tests check it against the official protobuf runtime). ``docs/log_format.md`` prints the
schemas as a ``.proto``.
"""

from __future__ import annotations

import functools
import struct
from typing import Any

import numpy as np
from google.protobuf import descriptor_pb2

__all__ = ["PACKAGE", "ARRAY_BATCH", "AXIS_SAMPLE", "VECTOR_SAMPLE", "VALUE_FIELDS", "WIDEN", "SAMPLE_FIELDS",
           "FILTERS", "file_descriptor_set", "encode_batch", "decode_batch", "pack_values", "pack_smallest", "unpack_values"]  # fmt: skip

PACKAGE = "robowing.log"
ARRAY_BATCH = f"{PACKAGE}.ArrayBatch"
AXIS_SAMPLE = f"{PACKAGE}.AxisSample"
VECTOR_SAMPLE = f"{PACKAGE}.Vector3Sample"

#: ArrayBatch value fields by stored numpy dtype: (field name, field number, protobuf type).
_F = descriptor_pb2.FieldDescriptorProto
VALUE_FIELDS = {
    "float32": ("f32", 10, _F.TYPE_FLOAT),
    "float64": ("f64", 11, _F.TYPE_DOUBLE),
    "int32": ("i32", 12, _F.TYPE_SFIXED32),
    "int64": ("i64", 13, _F.TYPE_SFIXED64),
    "uint32": ("u32", 14, _F.TYPE_FIXED32),
    "uint64": ("u64", 15, _F.TYPE_FIXED64),
    "bool": ("b", 16, _F.TYPE_BOOL),
}
#: Narrow integer dtypes are widened to the protobuf type that holds them (and cast back).
WIDEN = {"int8": "int32", "int16": "int32", "uint8": "uint32", "uint16": "uint32"}
SAMPLE_FIELDS = {"axis": ("roll", "pitch", "yaw"), "vector": ("x", "y", "z")}


#: The comment of each message and field (``SourceCodeInfo`` in the descriptor, so a viewer or
#: ``protoc --decode`` user reads what each field holds and in which unit).
COMMENTS = {
    "ArrayBatch": (
        "Rows first_row .. first_row + n_rows - 1 of one array channel of a run (the channel's metadata names "
        "its unit per column: unit, components, units)",
        {
            "first_row": "index of the batch's first row in the channel (time sample)",
            "n_rows": "number of rows (time samples) in the batch",
            "row_shape": "shape of one row: [] for a (T,) channel, [6] for (T, 6)",
            "t0_s": "simulated time of the first row [s], from the run's start",
            "dtype": "the stored numpy dtype: names the one value field that is set",
            "f32": "values, row-major (C order), little-endian, when dtype is float32",
            "f64": "values when dtype is float64 (the time base t_s)",
            "i32": "values when dtype is int32 (int8 and int16 widened)", "i64": "values when dtype is int64",
            "u32": "values when dtype is uint32 (uint8 and uint16 widened)", "u64": "values when dtype is uint64",
            "b": "values when dtype is bool",
            "filter": "empty: the values are in the field dtype names; else how packed holds them (formats 2, 3): "
                      "'shuffle' (the values column by column, then their bytes plane by plane: every value's byte 0, "
                      "then byte 1, ...) or 'delta-shuffle' (as shuffle, each column's unsigned integer view first "
                      "replaced by its differences from the previous row, modulo 2^bits, the first row as it is); "
                      "'delta2-shuffle', 'delta3-shuffle' (format 3): the differences taken twice, three times",
            "packed": "the values (dtype, little-endian) as filter says, when filter is set",
        },
    ),
    "AxisSample": (
        "One sample of a torque about the stroke plane's roll, pitch and yaw axes, for viewers (the channel's unit: N·mm)",
        {"t_s": "simulated time [s]", "roll": "about x_s (roll > 0: right wing down)", "pitch": "about y_s (pitch > 0: nose up)",
         "yaw": "about z_s (yaw > 0: nose right)"},
    ),
    "Vector3Sample": (
        "One sample of a force along the stroke plane's x, y, z axes, for viewers (the channel's unit: mN)",
        {"t_s": "simulated time [s]", "x": "along x_s (forward)", "y": "along y_s (right)", "z": "along z_s (down)"},
    ),
}  # fmt: skip


def _comment(fdp: descriptor_pb2.FileDescriptorProto) -> None:
    """Leading comments on every message and field, from :data:`COMMENTS`."""
    for i, msg in enumerate(fdp.message_type):
        text, fields = COMMENTS[msg.name]
        fdp.source_code_info.location.add(path=[4, i], span=[0, 0, 0], leading_comments=f" {text}\n")
        for j, field in enumerate(msg.field):
            fdp.source_code_info.location.add(path=[4, i, 2, j], span=[0, 0, 0], leading_comments=f" {fields[field.name]}\n")


def _file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    fdp = descriptor_pb2.FileDescriptorProto(name="robowing/log.proto", package=PACKAGE, syntax="proto3")
    batch = fdp.message_type.add(name="ArrayBatch")
    opt, rep = _F.LABEL_OPTIONAL, _F.LABEL_REPEATED
    batch.field.add(name="first_row", number=1, type=_F.TYPE_UINT32, label=opt)
    batch.field.add(name="n_rows", number=2, type=_F.TYPE_UINT32, label=opt)
    batch.field.add(name="row_shape", number=3, type=_F.TYPE_UINT32, label=rep)
    batch.field.add(name="t0_s", number=4, type=_F.TYPE_DOUBLE, label=opt)
    batch.field.add(name="dtype", number=5, type=_F.TYPE_STRING, label=opt)
    for name, number, ftype in VALUE_FIELDS.values():
        batch.field.add(name=name, number=number, type=ftype, label=rep)
    batch.field.add(name="filter", number=6, type=_F.TYPE_STRING, label=opt)
    batch.field.add(name="packed", number=17, type=_F.TYPE_BYTES, label=opt)
    # Flat samples for viewers: a time and three named doubles (rerun decodes them to numeric
    # columns, Foxglove plots them by field path). Both have the same wire layout.
    for msg_name, names in (("AxisSample", SAMPLE_FIELDS["axis"]), ("Vector3Sample", SAMPLE_FIELDS["vector"])):
        sample = fdp.message_type.add(name=msg_name)
        sample.field.add(name="t_s", number=1, type=_F.TYPE_DOUBLE, label=opt)
        for i, axis in enumerate(names, start=2):
            sample.field.add(name=axis, number=i, type=_F.TYPE_DOUBLE, label=opt)
    _comment(fdp)
    return fdp


def file_descriptor_set() -> bytes:
    """The serialized ``FileDescriptorSet``: the data of every schema in the file."""
    return descriptor_pb2.FileDescriptorSet(file=[_file_descriptor()]).SerializeToString(deterministic=True)


# Protobuf wire format, written directly (the tests check it against the protobuf runtime).


@functools.lru_cache(maxsize=4096)
def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _key(number: int, wire_type: int) -> bytes:
    return _varint((number << 3) | wire_type)


def _len_field(number: int, payload: bytes) -> bytes:
    return _key(number, 2) + _varint(len(payload)) + payload


#: The ``filter`` values of a packed batch, see :func:`pack_values`: format 2 wrote the first
#: two, format 3 adds the second and third differences (smooth signals sampled hundreds of times
#: a stroke: the true wrenches, the kinematics; ~20 % fewer bytes than the first difference).
FILTERS = ("shuffle", "delta-shuffle", "delta2-shuffle", "delta3-shuffle")
#: How many times each filter differences a column before the byte planes.
_DELTA_ORDER = {"shuffle": 0, "delta-shuffle": 1, "delta2-shuffle": 2, "delta3-shuffle": 3}


def _columns_uint(rows: np.ndarray, dtype=None) -> np.ndarray:
    """(columns, n) the unsigned-integer view of ``rows`` (n, *row_shape) as ``dtype`` (default
    its own), column by column (each column's n values in time order), little-endian."""
    a = np.asarray(rows)
    dt = np.dtype(dtype if dtype is not None else a.dtype).newbyteorder("<")
    n = a.shape[0]
    cols = np.array(a.reshape(n, -1).T, dtype=dt, order="C")  # a copy (differenced in place); the cast in the same pass
    return cols.view(f"<u{dt.itemsize}")


def _differenced(u: np.ndarray, order: int) -> np.ndarray:
    """``u`` (columns, n) with each column replaced ``order`` times by its differences from the
    previous value, modulo 2^bits (the first value as it is): exact for any bits. A new array
    (``u`` itself for order 0)."""
    for _ in range(order):
        d = np.empty_like(u)
        d[:, :1] = u[:, :1]
        np.subtract(u[:, 1:], u[:, :-1], out=d[:, 1:])  # one pass, no overlap
        u = d
    return u


def _planes(u: np.ndarray) -> bytes:
    """The values of ``u`` byte plane by byte plane: every value's byte 0, then byte 1, …"""
    width = u.dtype.itemsize
    flat = u.reshape(-1)
    planes = np.empty((width, flat.size), dtype=np.uint8)
    planes[0] = flat  # the low byte (the cast truncates)
    for k in range(1, width):  # shifts: faster than numpy's strided byte transpose
        planes[k] = flat >> flat.dtype.type(8 * k)
    return planes.tobytes()


def pack_values(rows: np.ndarray, filter_: str) -> bytes:
    """Rows (n, *row_shape) as ``filter_`` packs them: column by column (each column's n values
    in time order), for ``delta<k>-shuffle`` each column's unsigned-integer view replaced k
    times (``delta-shuffle``: once) by its wrap-around differences from the previous row, then
    the bytes plane by plane. Lossless and exact for any dtype; a byte-oriented compressor then
    sees the slowly varying high bytes of smooth signals together (the shuffle of Blosc and HDF5)."""
    if filter_ not in _DELTA_ORDER:
        raise ValueError(f"ArrayBatch filter {filter_!r} unknown")
    if np.asarray(rows).size == 0:
        return b""
    return _planes(_differenced(_columns_uint(rows), _DELTA_ORDER[filter_]))


def pack_smallest(rows: np.ndarray, dtype, sample_rows: int) -> tuple[str, bytes]:
    """(filter, packed) of ``rows`` as ``dtype`` with the filter of :data:`FILTERS` whose
    values, on ``sample_rows`` rows from the middle, need the fewest bits: the sum over the
    sample of each value's bit length, the value read as a signed integer of its width (what an
    entropy coder spends on it, roughly; ties: the first in :data:`FILTERS`). Measured on the
    default sweep, the file is within 0.1 % of choosing by the compressed size of every packing,
    at a twentieth of the cost. The differences of the sample are those of the whole (taken
    on the sample and the rows before it); only the chosen filter's are taken on every row."""
    a = np.asarray(rows)
    n = a.shape[0]
    if n == 0 or a.size == 0:
        return FILTERS[0], b""
    u = _columns_uint(a, dtype)
    top = max(_DELTA_ORDER.values())
    start = max(0, (n - sample_rows) // 2)
    lead = min(start, top)
    window = u[:, start - lead : start + sample_rows]
    signed = f"<i{u.dtype.itemsize}"
    bits = []
    for f in FILTERS:
        if _DELTA_ORDER[f]:
            window = _differenced(window, 1)  # one order more; exact from the window's row `order` on
        bits.append(np.frexp(window[:, lead:].view(signed).astype(np.float64))[1].sum())  # bit lengths of |value|
    best = FILTERS[int(np.argmin(bits))]
    return best, _planes(_differenced(u, _DELTA_ORDER[best]))


def unpack_values(packed, dtype: np.dtype, shape: tuple[int, ...], filter_: str) -> np.ndarray:
    """The inverse of :func:`pack_values`: rows of ``shape`` (n, *row_shape) and ``dtype``."""
    if filter_ not in _DELTA_ORDER:
        raise ValueError(f"ArrayBatch filter {filter_!r} unknown")
    dtype = np.dtype(dtype).newbyteorder("<")
    width, n = dtype.itemsize, shape[0]
    total = int(np.prod(shape, dtype=np.int64))
    planes = np.frombuffer(packed, dtype=np.uint8)
    if planes.size != total * width:
        raise ValueError(f"packed ArrayBatch holds {planes.size} bytes, not {total * width}")
    if total == 0:
        return np.zeros(shape, dtype=dtype)
    planes = planes.reshape(width, total)
    values = np.empty((total, width), dtype=np.uint8)
    for k in range(width):
        values[:, k] = planes[k]
    cols = values.view(f"<u{width}").reshape(-1, n)
    for _ in range(_DELTA_ORDER[filter_]):
        cols = np.cumsum(cols, axis=1, dtype=cols.dtype)  # wraps modulo 2^bits: the exact inverse
    return np.ascontiguousarray(cols.T).view(dtype).reshape(shape)


def encode_batch(first_row: int, rows: np.ndarray, t0_s: float, stored: str, filter_: str = "", packed: bytes | None = None) -> bytes:
    """One ``ArrayBatch``: rows (n, *row_shape) of dtype ``stored``, row-major, little-endian in
    the dtype's value field, or (``filter_``, formats 2 and 3) packed by :func:`pack_values`
    (``packed``: that packing, when the caller has it already)."""
    number = VALUE_FIELDS[stored][1]
    shape = b"".join(_varint(int(k)) for k in rows.shape[1:])
    out = [_key(1, 0) + _varint(first_row), _key(2, 0) + _varint(rows.shape[0])]
    if shape:
        out.append(_len_field(3, shape))
    out.append(_key(4, 1) + struct.pack("<d", t0_s))
    out.append(_len_field(5, stored.encode()))
    if filter_:
        out.append(_len_field(6, filter_.encode()))
        out.append(_len_field(17, packed if packed is not None else pack_values(np.asarray(rows, dtype=stored), filter_)))
    else:
        out.append(_len_field(number, np.ascontiguousarray(rows, dtype=np.dtype(stored).newbyteorder("<")).tobytes()))
    return b"".join(out)


def _read_varint(buf: memoryview, pos: int) -> tuple[int, int]:
    result = shift = 0
    while True:
        if pos >= len(buf) or shift > 63:
            raise ValueError("truncated or invalid varint")
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        if not b & 0x80:
            return result, pos
        shift += 7


def _decode_fields(data: bytes) -> dict[int, Any]:
    """Top-level fields of a protobuf message: number -> int (varint), bytes (fixed/len-delimited)."""
    buf = memoryview(data)
    pos, out = 0, {}
    while pos < len(buf):
        key, pos = _read_varint(buf, pos)
        number, wire = key >> 3, key & 7
        if wire == 0:
            out[number], pos = _read_varint(buf, pos)
        elif wire == 1:
            out[number], pos = bytes(buf[pos : pos + 8]), pos + 8
        elif wire == 5:
            out[number], pos = bytes(buf[pos : pos + 4]), pos + 4
        elif wire == 2:
            n, pos = _read_varint(buf, pos)
            out[number], pos = buf[pos : pos + n], pos + n
        else:
            raise ValueError(f"unsupported protobuf wire type {wire}")
        if pos > len(buf):
            raise ValueError("truncated protobuf message")
    return out


def decode_batch(data: bytes) -> tuple[int, np.ndarray]:
    """(first_row, rows) of one ``ArrayBatch``."""
    f = _decode_fields(data)
    first_row, n_rows = f.get(1, 0), f.get(2, 0)
    shape, pos, packed = [], 0, f.get(3, b"")
    while pos < len(packed):
        k, pos = _read_varint(packed, pos)
        shape.append(k)
    stored = bytes(f.get(5, b"")).decode()
    if stored not in VALUE_FIELDS:
        raise ValueError(f"ArrayBatch dtype {stored!r} unknown")
    filter_ = bytes(f.get(6, b"")).decode()
    if filter_:
        return first_row, unpack_values(f.get(17, b""), np.dtype(stored), (n_rows, *shape), filter_).astype(stored, copy=False)
    values = np.frombuffer(f.get(VALUE_FIELDS[stored][1], b""), dtype=np.dtype(stored).newbyteorder("<"))
    return first_row, values.reshape((n_rows, *shape)).astype(stored, copy=False)


