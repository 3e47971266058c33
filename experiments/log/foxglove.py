"""Foxglove's well-known 3-D schemas, built in code, and their wire format written with numpy.

Foxglove's 3D panel draws a scene from messages of a few schemas it knows by name
(``foxglove.FrameTransform``: where a frame is; ``foxglove.SceneUpdate``: meshes, lines and
arrows in a frame). This module builds those schemas' ``FileDescriptorSet`` from the table
:data:`MESSAGES` (field names and numbers as Foxglove publishes them in its ``.proto`` files,
one file per message, ``foxglove/<Message>.proto``; ``tests/test_foxglove.py`` compares every
field with the ``foxglove-schemas-protobuf`` package and decodes what is written with it), so
the writer needs no package of Foxglove's. The descriptors carry a comment per message and
field (``SourceCodeInfo``), with the units robowing writes in them.

Encoding. A run's frame transforms and force arrows are thousands of messages of one layout:
they are encoded here column-wise, every field of every message at once (:class:`Columns`), a
message's bytes being the concatenation of its columns' valid bytes (varints take 1–10 bytes,
so each column holds a width and a per-row length). The few messages written once per run
(the meshes) are built with the protobuf runtime from the same descriptors
(:func:`message_class`).
"""

from __future__ import annotations

import functools

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, duration_pb2, message_factory, timestamp_pb2

__all__ = ["FRAME_TRANSFORM", "SCENE_UPDATE", "MESSAGES", "file_descriptor_set", "message_class", "Columns", "quaternions_xyzw"]

FRAME_TRANSFORM = "foxglove.FrameTransform"
SCENE_UPDATE = "foxglove.SceneUpdate"

_TIMESTAMP = "google.protobuf.Timestamp"
_DURATION = "google.protobuf.Duration"

#: Foxglove's messages that a ``SceneUpdate`` or ``FrameTransform`` reaches, in dependency order:
#: name -> (comment, fields). A field is ``(name, type, comment)``, numbered 1, 2, … in order
#: (as in Foxglove's files); a type ``*T`` is ``repeated T``; scalar types are protobuf's names.
MESSAGES: dict[str, tuple[str, list[tuple[str, str, str]]]] = {
    "Vector3": ("A vector in 3-D space (robowing: metres, or a scale factor).", [
        ("x", "double", "x coordinate length"), ("y", "double", "y coordinate length"), ("z", "double", "z coordinate length")]),
    "Quaternion": ("A unit quaternion (x, y, z, w) representing a rotation in 3-D space.", [
        ("x", "double", "x value"), ("y", "double", "y value"), ("z", "double", "z value"), ("w", "double", "w value (the scalar part)")]),
    "Color": ("A colour in the RGBA colour space, each component in [0, 1].", [
        ("r", "double", "red"), ("g", "double", "green"), ("b", "double", "blue"), ("a", "double", "alpha (opacity)")]),
    "Point3": ("A point in 3-D space (robowing: metres).", [
        ("x", "double", "x coordinate position"), ("y", "double", "y coordinate position"), ("z", "double", "z coordinate position")]),
    "Pose": ("A position and orientation of an object in 3-D space.", [
        ("position", "foxglove.Vector3", "point denoting the position [m]"),
        ("orientation", "foxglove.Quaternion", "quaternion denoting the orientation")]),
    "KeyValuePair": ("A key with its associated value.", [("key", "string", "key"), ("value", "string", "value")]),
    "ArrowPrimitive": ("A primitive representing an arrow, pointing along +x of its pose (robowing: a force, "
                       "its length the force times the scale named in the entity's metadata).", [
        ("pose", "foxglove.Pose", "position of the arrow's tail and orientation of the arrow"),
        ("shaft_length", "double", "length of the arrow shaft [m]"), ("shaft_diameter", "double", "diameter of the arrow shaft [m]"),
        ("head_length", "double", "length of the arrow head [m]"), ("head_diameter", "double", "diameter of the arrow head [m]"),
        ("color", "foxglove.Color", "colour of the arrow")]),
    "CubePrimitive": ("A primitive representing a cube or rectangular prism.", [
        ("pose", "foxglove.Pose", "position of the centre and orientation"), ("size", "foxglove.Vector3", "size along each axis [m]"),
        ("color", "foxglove.Color", "colour")]),
    "SpherePrimitive": ("A primitive representing a sphere or ellipsoid (robowing: the insect's body).", [
        ("pose", "foxglove.Pose", "position of the centre and orientation"), ("size", "foxglove.Vector3", "diameter along each axis [m]"),
        ("color", "foxglove.Color", "colour")]),
    "CylinderPrimitive": ("A primitive representing a cylinder, elliptic cylinder or truncated cone.", [
        ("pose", "foxglove.Pose", "position of the centre and orientation"), ("size", "foxglove.Vector3", "size of the bounding box [m]"),
        ("bottom_scale", "double", "0-1, ratio of the bottom face's diameter to the box's"),
        ("top_scale", "double", "0-1, ratio of the top face's diameter to the box's"), ("color", "foxglove.Color", "colour")]),
    "LinePrimitive": ("A primitive representing a series of points connected by lines (robowing: edges and stroke arcs).", [
        ("type", "foxglove.LinePrimitive.Type", "drawing primitive"), ("pose", "foxglove.Pose", "origin of the points' frame"),
        ("thickness", "double", "line thickness [m, or pixels when scale_invariant]"),
        ("scale_invariant", "bool", "whether thickness is in pixels rather than metres"),
        ("*points", "foxglove.Point3", "points along the line [m]"), ("color", "foxglove.Color", "solid colour of the line"),
        ("*colors", "foxglove.Color", "per-point colours (empty: color)"), ("*indices", "fixed32", "indices into points (empty: in order)")]),
    "TriangleListPrimitive": ("A primitive representing a set of triangles (robowing: a wing's planform).", [
        ("pose", "foxglove.Pose", "origin of the points' frame"), ("*points", "foxglove.Point3", "vertices [m]"),
        ("color", "foxglove.Color", "solid colour"), ("*colors", "foxglove.Color", "per-vertex colours (empty: color)"),
        ("*indices", "fixed32", "three indices into points per triangle (empty: points in threes)")]),
    "TextPrimitive": ("A primitive representing a text label.", [
        ("pose", "foxglove.Pose", "position of the centre of the text box and orientation"), ("billboard", "bool", "whether the text faces the camera"),
        ("font_size", "double", "font size"), ("scale_invariant", "bool", "whether font_size is in pixels"),
        ("color", "foxglove.Color", "colour"), ("text", "string", "the text")]),
    "ModelPrimitive": ("A primitive representing a 3-D model file.", [
        ("pose", "foxglove.Pose", "origin of the model"), ("scale", "foxglove.Vector3", "scale factor per axis"),
        ("color", "foxglove.Color", "solid colour when override_color"), ("override_color", "bool", "whether to use color"),
        ("url", "string", "URL of the model"), ("media_type", "string", "MIME type of data"), ("data", "bytes", "embedded model")]),
    "SceneEntity": ("A visual element in a 3-D scene; an entity replaces the one of the same id on its topic.", [
        ("timestamp", _TIMESTAMP, "time of the entity (robowing: simulated time from the run's start)"),
        ("frame_id", "string", "frame the entity's poses are in"), ("id", "string", "identifier, unique per topic"),
        ("lifetime", _DURATION, "how long the entity lasts (0: until replaced or deleted)"),
        ("frame_locked", "bool", "whether the entity moves with its frame after its timestamp"),
        ("*metadata", "foxglove.KeyValuePair", "additional user-provided metadata (robowing: units, scale)"),
        ("*arrows", "foxglove.ArrowPrimitive", "arrows"), ("*cubes", "foxglove.CubePrimitive", "cubes"),
        ("*spheres", "foxglove.SpherePrimitive", "spheres"), ("*cylinders", "foxglove.CylinderPrimitive", "cylinders"),
        ("*lines", "foxglove.LinePrimitive", "lines"), ("*triangles", "foxglove.TriangleListPrimitive", "triangles"),
        ("*texts", "foxglove.TextPrimitive", "texts"), ("*models", "foxglove.ModelPrimitive", "models")]),
    "SceneEntityDeletion": ("A command to remove one or all entities from the scene.", [
        ("timestamp", _TIMESTAMP, "time of the deletion"), ("type", "foxglove.SceneEntityDeletion.Type", "which entities"),
        ("id", "string", "the entity's id when type is MATCHING_ID")]),
    "SceneUpdate": ("An update to the entities shown in a 3-D scene.", [
        ("*deletions", "foxglove.SceneEntityDeletion", "scene entities to delete"),
        ("*entities", "foxglove.SceneEntity", "scene entities to add or replace")]),
    "FrameTransform": ("A transform between two frames: the child frame's pose in the parent frame (robowing: "
                       "lab L -> stroke plane S -> each wing W, earth E -> body B; docs/frames.md).", [
        ("timestamp", _TIMESTAMP, "time of the transform (robowing: simulated time from the run's start)"),
        ("parent_frame_id", "string", "name of the parent frame"), ("child_frame_id", "string", "name of the child frame"),
        ("translation", "foxglove.Vector3", "the child's origin in the parent frame [m]"),
        ("rotation", "foxglove.Quaternion", "the child's orientation in the parent frame (R_child_to_parent)")]),
}  # fmt: skip
_ENUMS = {
    "LinePrimitive": ("Type", [("LINE_STRIP", "connected line segments: 0-1, 1-2, …"), ("LINE_LOOP", "closed polygon: 0-1, …, n-0"),
                               ("LINE_LIST", "individual segments: 0-1, 2-3, …")]),
    "SceneEntityDeletion": ("Type", [("MATCHING_ID", "delete the entity of the given id"), ("ALL", "delete every entity")]),
}  # fmt: skip

_F = descriptor_pb2.FieldDescriptorProto
_SCALARS = {"double": _F.TYPE_DOUBLE, "bool": _F.TYPE_BOOL, "string": _F.TYPE_STRING, "fixed32": _F.TYPE_FIXED32, "bytes": _F.TYPE_BYTES}
_TYPE_FILES = {_TIMESTAMP: "google/protobuf/timestamp.proto", _DURATION: "google/protobuf/duration.proto"}


def _comment(info: descriptor_pb2.SourceCodeInfo, path: list[int], text: str) -> None:
    info.location.add(path=path, span=[0, 0, 0], leading_comments=f" {text}\n")


def _message_file(name: str) -> descriptor_pb2.FileDescriptorProto:
    comment, fields = MESSAGES[name]
    fdp = descriptor_pb2.FileDescriptorProto(name=f"foxglove/{name}.proto", package="foxglove", syntax="proto3")
    msg = fdp.message_type.add(name=name)
    info = fdp.source_code_info
    _comment(info, [4, 0], comment)
    deps = set()
    for i, (fname, ftype, fcomment) in enumerate(fields):
        repeated = fname.startswith("*")
        field = msg.field.add(name=fname.lstrip("*"), number=i + 1, label=_F.LABEL_REPEATED if repeated else _F.LABEL_OPTIONAL)
        if ftype in _SCALARS:
            field.type = _SCALARS[ftype]
        elif ftype.endswith(".Type"):
            field.type, field.type_name = _F.TYPE_ENUM, f".{ftype}"
        else:
            field.type, field.type_name = _F.TYPE_MESSAGE, f".{ftype}"
            deps.add(_TYPE_FILES.get(ftype) or f"foxglove/{ftype.split('.')[1]}.proto")
        field.json_name = "".join(w.capitalize() if k else w for k, w in enumerate(field.name.split("_")))
        _comment(info, [4, 0, 2, i], fcomment)
    if name in _ENUMS:
        ename, values = _ENUMS[name]
        enum = msg.enum_type.add(name=ename)
        for k, (vname, vcomment) in enumerate(values):
            enum.value.add(name=vname, number=k)
            _comment(info, [4, 0, 4, 0, 2, k], vcomment)
    fdp.dependency.extend(sorted(deps))
    return fdp


@functools.lru_cache(maxsize=None)
def _files() -> tuple[bytes, ...]:
    """Every file in dependency order, serialized: Google's two well-known types, then Foxglove's."""
    out = []
    for module in (timestamp_pb2, duration_pb2):
        fdp = descriptor_pb2.FileDescriptorProto()
        module.DESCRIPTOR.CopyToProto(fdp)
        out.append(fdp.SerializeToString(deterministic=True))
    out += [_message_file(name).SerializeToString(deterministic=True) for name in MESSAGES]
    return tuple(out)


def _needed(root: str) -> list[str]:
    """The files message ``root`` reaches, dependencies first."""
    files = {descriptor_pb2.FileDescriptorProto.FromString(b).name: b for b in _files()}
    order: list[str] = []

    def visit(fname):
        if fname in order:
            return
        for dep in descriptor_pb2.FileDescriptorProto.FromString(files[fname]).dependency:
            visit(dep)
        order.append(fname)

    visit(f"foxglove/{root}.proto")
    return order


@functools.lru_cache(maxsize=None)
def file_descriptor_set(schema: str) -> bytes:
    """The serialized ``FileDescriptorSet`` of ``schema`` (e.g. ``"foxglove.SceneUpdate"``): its
    file and every file it depends on, as an MCAP protobuf schema's data holds them."""
    files = {descriptor_pb2.FileDescriptorProto.FromString(b).name: b for b in _files()}
    fds = descriptor_pb2.FileDescriptorSet()
    for fname in _needed(schema.split(".", 1)[1]):
        fds.file.add().ParseFromString(files[fname])
    return fds.SerializeToString(deterministic=True)


@functools.lru_cache(maxsize=1)
def _pool() -> descriptor_pool.DescriptorPool:
    # A pool of our own: the default pool may already hold Foxglove's files from its package.
    pool = descriptor_pool.DescriptorPool()
    for data in _files():
        pool.Add(descriptor_pb2.FileDescriptorProto.FromString(data))
    return pool


def message_class(schema: str):
    """The protobuf runtime's class of ``schema`` (``"foxglove.SceneUpdate"``, …), from these
    descriptors: for the messages written once per run."""
    return message_factory.GetMessageClass(_pool().FindMessageTypeByName(schema))


# -- column-wise wire format -------------------------------------------------------------------


def _varints(values: np.ndarray) -> tuple[np.ndarray, np.ndarray | int]:
    """(bytes (n, w) uint8, lengths (n,), or an int when every varint takes w bytes) of the
    base-128 varints of ``values`` (uint64), w the longest."""
    v = np.asarray(values, dtype=np.uint64)
    # A varint has one byte per 7 bits: 1 + the number of 7-bit boundaries at or below v
    # (exact integer comparisons, no float log2).
    top = int(v.max()) if v.size else 0
    width = 1 + int(np.count_nonzero(top >= _VARINT_STEPS))
    groups = ((v[:, None] >> (np.arange(width, dtype=np.uint64) * np.uint64(7))) & np.uint64(0x7F)).astype(np.uint8)
    if width == 1:
        return groups, 1
    lengths = 1 + np.searchsorted(_VARINT_STEPS[: width - 1], v, side="right").astype(np.int64)
    np.bitwise_or(groups, 0x80, out=groups, where=np.arange(width)[None, :] < (lengths[:, None] - 1))
    if lengths.min() == width:
        return groups, width
    return groups, lengths


#: 2^7, 2^14, …, 2^63: a value at or above the k-th needs more than k varint bytes.
_VARINT_STEPS = np.uint64(1) << (np.arange(1, 10, dtype=np.uint64) * np.uint64(7))


def varint(n: int) -> bytes:
    """One base-128 varint."""
    out = bytearray()
    while True:
        b, n = n & 0x7F, n >> 7
        out.append(b | 0x80 if n else b)
        if not n:
            return bytes(out)


def _key(number: int, wire_type: int) -> bytes:
    return varint((number << 3) | wire_type)


class Columns:
    """``n`` protobuf messages of one layout, built field by field, every message at once.

    Each piece is either bytes that every message shares (a key, a string field: kept once, and
    consecutive ones merged) or a block of bytes ``(n, width)`` of which the first
    ``lengths[i]`` are row i's; a message is its pieces' valid bytes in order. Fields are
    written in field-number order, every field present (explicit zeros are valid proto3), so
    decoders read the usual messages. :meth:`tobytes` lays all the pieces side by side in one
    ``(n, total width)`` array and keeps the valid bytes: a handful of numpy calls per message
    layout, whatever the number of fields.
    """

    def __init__(self, n: int):
        self.n = n
        #: (block (n, w) uint8 or None, shared bytes (for block None), lengths: int or (n,) int64)
        self.pieces: list[tuple[np.ndarray | None, bytes, np.ndarray | int]] = []

    def _add(self, block: np.ndarray, lengths: np.ndarray | int) -> None:
        block = np.ascontiguousarray(block, dtype=np.uint8).reshape(self.n, -1)
        # A piece of one width in every message keeps its length as an int (most pieces: keys,
        # fixed-width values); an array only where the rows differ.
        self.pieces.append((block, b"", int(lengths) if np.ndim(lengths) == 0 else np.asarray(lengths, dtype=np.int64)))

    def raw(self, data: bytes) -> "Columns":
        """The same bytes in every message."""
        if self.pieces and self.pieces[-1][0] is None:
            _, shared, _ = self.pieces.pop()
            data = shared + data
        self.pieces.append((None, bytes(data), len(data)))
        return self

    def varint(self, number: int, values) -> "Columns":
        self.raw(_key(number, 0))
        self._add(*_varints(np.broadcast_to(np.asarray(values, dtype=np.uint64), (self.n,))))
        return self

    def double(self, number: int, values) -> "Columns":
        return self._fixed64(number, np.asarray(values, dtype=np.float64).reshape(-1, 1) if np.ndim(values) else np.full((self.n, 1), float(values)))

    def _fixed64(self, first: int, values: np.ndarray) -> "Columns":
        """Fields first, first + 1, … (wire type 1) from the columns of ``values`` (n, k): one
        block of k keys and doubles."""
        k = values.shape[1]
        if first + k - 1 > 15:  # keys of two bytes and more: field by field
            for j in range(k):
                self.raw(_key(first + j, 1))
                self._add(np.ascontiguousarray(np.broadcast_to(values[:, j], (self.n,)), dtype="<f8").view(np.uint8).reshape(self.n, 8), 8)
            return self
        block = np.empty((self.n, k, 9), dtype=np.uint8)
        block[:, :, 0] = [((first + j) << 3) | 1 for j in range(k)]  # one-byte keys: fields 1-15
        block[:, :, 1:] = np.ascontiguousarray(np.broadcast_to(values, (self.n, k)), dtype="<f8").view(np.uint8).reshape(self.n, k, 8)
        self.pieces.append((block.reshape(self.n, 9 * k), b"", 9 * k))
        return self

    def doubles(self, first: int, values: np.ndarray, single: bool = True) -> "Columns":
        """Fields first, first + 1, … from the columns of ``values`` (n, k); ``single``: rounded
        to float32 first (1e-7 relative — under a micrometre on a 0.2 m wing — where the
        display needs no more, and the zeroed low bytes compress away: the 3-D chunks shrink
        by about a third)."""
        values = np.asarray(values, dtype=np.float64).reshape(self.n, -1)
        if single:
            values = values.astype(np.float32).astype(np.float64)
        return self._fixed64(first, values)

    def string(self, number: int, text: str) -> "Columns":
        data = text.encode()
        return self.raw(_key(number, 2) + varint(len(data)) + data)

    def message(self, number: int, sub: "Columns") -> "Columns":
        """Field ``number`` holding the messages ``sub`` (same n)."""
        self.raw(_key(number, 2))
        lengths = sub._length()
        if isinstance(lengths, int):  # every message of sub has this length: one shared varint
            self.raw(varint(lengths))
        else:
            self._add(*_varints(lengths))
        for piece in sub.pieces:
            if piece[0] is None:
                self.raw(piece[1])
            else:
                self.pieces.append(piece)
        return self

    def _length(self) -> np.ndarray | int:
        """The byte length of each message: an int when they all have it, else (n,)."""
        fixed = sum(lens for _, _, lens in self.pieces if isinstance(lens, int))
        variable = [lens for _, _, lens in self.pieces if not isinstance(lens, int)]
        if not variable:
            return fixed
        total = fixed + variable[0]
        for lens in variable[1:]:
            total = total + lens
        return total

    def lengths(self) -> np.ndarray:
        """(n,) the byte length of each message."""
        fixed = sum(lens for _, _, lens in self.pieces if isinstance(lens, int))
        total = np.full(self.n, fixed, dtype=np.int64)
        for _, _, lens in self.pieces:
            if not isinstance(lens, int):
                total += lens
        return total

    def prefix(self, block: np.ndarray) -> "Columns":
        """Put fixed-width bytes ``block`` (n, w) before every message (an MCAP record header)."""
        block = np.ascontiguousarray(block, dtype=np.uint8).reshape(self.n, -1)
        self.pieces.insert(0, (block, b"", np.full(self.n, block.shape[1], dtype=np.int64)))
        return self

    def tobytes(self) -> bytes:
        """The n messages, concatenated."""
        widths = [len(shared) if block is None else block.shape[1] for block, shared, _ in self.pieces]
        out = np.empty((self.n, sum(widths)), dtype=np.uint8)
        at, variable = 0, []
        for (block, shared, lens), w in zip(self.pieces, widths):
            out[:, at : at + w] = np.frombuffer(shared, dtype=np.uint8) if block is None else block
            if not (isinstance(lens, int) and lens == w):
                variable.append((at, w, lens))
            at += w
        if not variable:
            return out.tobytes()  # every byte of every piece is valid
        valid = np.ones(out.shape, dtype=bool)
        for at, w, lens in variable:
            valid[:, at : at + w] = np.arange(w)[None, :] < np.reshape(lens, (-1, 1))
        return out[valid].tobytes()


def timestamp(cols_n: int, t_ns: np.ndarray) -> Columns:
    """``google.protobuf.Timestamp`` messages of times ``t_ns`` (n,) [ns, ≥ 0]."""
    t_ns = np.asarray(t_ns, dtype=np.uint64)
    return Columns(cols_n).varint(1, t_ns // np.uint64(1_000_000_000)).varint(2, t_ns % np.uint64(1_000_000_000))


#: Shepperd's rows: for pivot x, y, z, w, the indices into (c0 c1 c2 c3 s01 s02 s12 d21 d02 d10).
_PIVOT_TERMS = np.array([[0, 4, 5, 7], [4, 1, 6, 8], [5, 6, 2, 9], [7, 8, 9, 3]])


def quaternions_xyzw(R: np.ndarray) -> np.ndarray:
    """(…, 4) unit quaternions (x, y, z, w), w ≥ 0, of rotation matrices ``R`` (…, 3, 3)
    (Shepperd's method: the largest of 4x², 4y², 4z², 4w² is the pivot, so no division by a
    small number)."""
    R = np.asarray(R, dtype=np.float64)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = m00 + m11 + m22
    cand = np.stack([1 + 2 * m00 - tr, 1 + 2 * m11 - tr, 1 + 2 * m22 - tr, 1 + tr], axis=-1)
    d21, d02, d10 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    s01, s02, s12 = R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1]
    # The row of each pivot (divided by 2 sqrt(its pivot's candidate) below), picked from the ten
    # distinct terms: c0 c1 c2 c3 s01 s02 s12 d21 d02 d10.
    terms = np.concatenate([cand, np.stack([s01, s02, s12, d21, d02, d10], axis=-1)], axis=-1)
    k = np.argmax(cand, axis=-1)
    q = np.take_along_axis(terms, _PIVOT_TERMS[k], axis=-1)
    q /= 2.0 * np.sqrt(np.take_along_axis(cand, k[..., None], axis=-1))
    return q * np.where(q[..., 3:4] < 0, -1.0, 1.0)
