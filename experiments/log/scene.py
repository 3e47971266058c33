"""The 3-D scene of a run for Foxglove: frames, wing meshes and force arrows (``foxglove.*`` schemas).

Built from what a run logs (its ``kinematics/*`` channels and each wing's measured wrench) and
its wing's planform, and written beside the run's channels by ``log.writer``:

* ``/<run>/3d/transforms`` (``foxglove.FrameTransform``, at :data:`DISPLAY_RATE_HZ`): the frame
  tree ``world`` → ``lab`` → ``<run>/stroke_plane`` → ``<run>/right_wing``, ``<run>/left_wing``.
  ``world`` is the lab turned over (x forward, y left, z **up**) so that Foxglove's camera,
  which orbits about +z, shows the tank the right way up; ``lab`` is L (z down), the stroke
  plane S and the wings W as ``docs/frames.md`` defines them. Frame ids carry the run id because
  Foxglove keeps one transform tree for all topics, and every run of a sweep has its own time
  from 0.
* ``/<run>/3d/wings`` (``foxglove.SceneUpdate``, once, at t = 0, frame-locked): each wing's
  planform (triangles) with its leading edge (red) and outline, in its wing frame; the stroke
  plane's circle of radius R, the tip's stroke arcs and its axes; the lab axes.
* ``/<run>/3d/forces`` (``foxglove.SceneUpdate``, at :data:`DISPLAY_RATE_HZ`): each wing's
  measured force (``<side>/measured/wrench_stroke``, in S) as an arrow from the span axis at the
  radius of gyration r̂₂R, :func:`force_arrow_scale_m_per_N` long per newton (the channel's
  ``scale_m_per_N`` metadata).

The scene is computed from the values the log stores (float32), so writing a run read back
gives the same bytes (the sweep's merge of an old part, ``robowing recover``). A record without
the kinematics channels has no scene; one whose wing does not load where it is written has the
frames only (no meshes, no arrows: both need the planform).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from robowing.experiments.log.foxglove import FRAME_TRANSFORM, SCENE_UPDATE, Columns, message_class, quaternions_xyzw, timestamp, varint

__all__ = ["DISPLAY_RATE_HZ", "SceneChannel", "run_scene", "wing_mesh", "force_arrow_scale_m_per_N", "SCENE_TOPICS", "frame_ids",
           "transform_messages", "arrow_entities", "split_messages", "add_line", "add_axes", "add_wing"]

#: Frames a second of simulated time on the 3-D channels. 25 Hz gives ≥ 55 frames a stroke at
#: the paper's highest frequency (0.45 Hz); with the meshes, the units and the indexes the default
#: sweep's file grows by 3.9 % (docs/log_format.md); frames at every sample (250 Hz) would
#: multiply the 3-D part by ten.
DISPLAY_RATE_HZ = 25.0
#: The 3-D topics of a run, ``/<run>/<suffix>``: suffix -> schema.
SCENE_TOPICS = {"3d/transforms": FRAME_TRANSFORM, "3d/wings": SCENE_UPDATE, "3d/forces": SCENE_UPDATE}
_SIDES = ("right", "left")
_WING_RGBA = {"right": (0.35, 0.67, 1.0, 0.8), "left": (1.0, 0.59, 0.35, 0.8)}
_AXIS_RGBA = ((0.86, 0.24, 0.24, 1.0), (0.24, 0.78, 0.24, 1.0), (0.24, 0.35, 0.9, 1.0))
_KINEMATICS = ("kinematics/phi_rad", "kinematics/psi_rad", "kinematics/R_stroke_to_lab", "kinematics/origin_lab_m")


@dataclass(frozen=True)
class SceneChannel:
    """One 3-D channel of a run: its topic, schema, channel metadata and messages
    (``data`` concatenated, ``lengths`` (m,) bytes each, ``t_ns`` (m,) their times)."""

    topic: str
    schema: str
    metadata: dict
    t_ns: np.ndarray
    data: bytes
    lengths: np.ndarray


def frame_ids(run_id: str) -> dict[str, str]:
    """The run's frame ids: ``world``, ``lab``, ``stroke_plane``, ``right_wing``, ``left_wing``."""
    return {"world": "world", "lab": "lab", "stroke_plane": f"{run_id}/stroke_plane", "right_wing": f"{run_id}/right_wing", "left_wing": f"{run_id}/left_wing"}


def wing_mesh(wing, n_radii: int = 48) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The blade as a triangle strip in its wing frame W [m]: ``(vertices (2N,3), triangles
    (2N−2,3), leading_edge (N,3), trailing_edge (N,3))``.

    At N radii from the blade root (``wing.root_offset_m``) to the tip (``wing.length_m``),
    cosine-spaced so the rounded ends are resolved, the leading edge lies ``x̂0 c(r)`` ahead of
    the span axis along x_w and the trailing edge ``(1 − x̂0) c(r)`` behind it
    (x̂0 = ``wing.rotation_axis_chord_fraction``; an outline's own edges), in the plane z_w = 0. The left wing's frame is
    the mirror image of the right one's, so the same vertices serve both.
    """
    theta = np.linspace(0.0, np.pi, int(n_radii))
    r = wing.root_offset_m + 0.5 * (1.0 - np.cos(theta)) * wing.blade_length_m
    if wing.axis_varies:  # an outline: its own edges at each radius
        x_le, x_te = wing.edges_m(r)
    else:
        c = wing.chord_m(r)
        x0 = wing.rotation_axis_chord_fraction
        x_le, x_te = x0 * c, -(1.0 - x0) * c
    le = np.stack([x_le, r, np.zeros_like(r)], axis=-1)
    te = np.stack([x_te, r, np.zeros_like(r)], axis=-1)
    vertices = np.empty((2 * len(r), 3))
    vertices[0::2], vertices[1::2] = le, te
    k = np.arange(len(r) - 1)
    a, b, cc, d = 2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3
    triangles = np.concatenate([np.stack([a, b, cc], -1), np.stack([b, d, cc], -1)]).astype(np.uint32)
    return vertices, triangles, le, te


def force_arrow_scale_m_per_N(forces, length_m: float) -> float:
    """Arrow length per newton: the largest force of any drawn arrow spans half the wing length."""
    peak = max((float(np.max(np.linalg.norm(f, axis=-1))) for f in forces if len(f)), default=0.0)
    return 0.5 * length_m / peak if peak > 0 else 0.0


def display_rows(t_s: np.ndarray, rate_hz: float = DISPLAY_RATE_HZ) -> np.ndarray:
    """The samples shown: every k-th, k the sample rate over ``rate_hz`` rounded up (so the
    display rate never exceeds ``rate_hz``), from the first."""
    t_s = np.asarray(t_s, dtype=np.float64)
    if len(t_s) < 2:
        return np.arange(len(t_s))
    dt = float(np.median(np.diff(t_s)))
    step = max(1, int(np.ceil(1.0 / (rate_hz * dt) - 1e-9))) if dt > 0 else 1
    return np.arange(0, len(t_s), step)


def _stored(a) -> np.ndarray:
    """What the log stores of a float channel (float32), as float64."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def transform_messages(t_ns: np.ndarray, parent: str, child: str, translation: np.ndarray | None, R_child_to_parent: np.ndarray) -> Columns:
    """``foxglove.FrameTransform`` messages, one per time (translation None: the origin)."""
    n = len(t_ns)
    cols = Columns(n).message(1, timestamp(n, t_ns)).string(2, parent).string(3, child)
    if translation is not None:
        cols.message(4, Columns(n).doubles(1, translation))
    return cols.message(5, Columns(n).doubles(1, quaternions_xyzw(R_child_to_parent)))


def _arrow_quaternions(direction: np.ndarray) -> np.ndarray:
    """(n, 4) x, y, z, w turning +x onto the unit vectors ``direction`` (n, 3) by the shortest
    arc; a zero vector gives the identity, −x a half turn about z."""
    d = np.asarray(direction, dtype=np.float64)
    q = np.stack([np.zeros(len(d)), -d[:, 2], d[:, 1], 1.0 + d[:, 0]], axis=-1)  # (x × d, 1 + x·d)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    back = norm[:, 0] < 1e-9
    q[back] = (0.0, 0.0, 1.0, 0.0)
    norm[back] = 1.0
    return q / norm


def arrow_entities(n: int, t_ns, frame: str, entity_id: str, tail: np.ndarray, vector: np.ndarray, rgba, length_ref_m: float) -> Columns:
    """``foxglove.SceneEntity`` messages holding one arrow each, from ``tail`` along ``vector`` (n, 3) [m]."""
    length = np.linalg.norm(vector, axis=-1)
    unit = np.divide(vector, length[:, None], out=np.zeros_like(vector), where=length[:, None] > 0)
    head = np.minimum(0.12 * length_ref_m, length)
    pose = Columns(n).message(1, Columns(n).doubles(1, tail)).message(2, Columns(n).doubles(1, _arrow_quaternions(unit)))
    arrow = (
        Columns(n).message(1, pose).double(2, length - head).double(3, 0.012 * length_ref_m).double(4, head)
        .double(5, 0.03 * length_ref_m).message(6, Columns(n).doubles(1, np.broadcast_to(rgba, (n, 4))))
    )  # fmt: skip
    return Columns(n).message(1, timestamp(n, t_ns)).string(2, frame).string(3, entity_id).message(7, arrow)


def split_messages(cols: Columns) -> list[bytes]:
    """The messages of ``cols``, one ``bytes`` each."""
    data, lengths = cols.tobytes(), cols.lengths()
    ends = np.cumsum(lengths)
    return [data[e - k : e] for e, k in zip(ends.tolist(), lengths.tolist())]


def add_line(entity, points: np.ndarray, rgba, thickness_m: float, loop: bool = False) -> None:
    """A ``LinePrimitive`` through ``points`` (n, 3) [m] in ``entity``'s frame."""
    line = entity.lines.add(type=1 if loop else 0, thickness=thickness_m)
    line.pose.orientation.w = 1.0
    for p in np.asarray(points, dtype=np.float64):
        line.points.add(x=p[0], y=p[1], z=p[2])
    line.color.r, line.color.g, line.color.b, line.color.a = rgba


def add_axes(entity, length_m: float, diameter_m: float) -> None:
    """The frame's +x, +y, +z as red, green, blue arrows (an arrow points along its pose's x)."""
    q = quaternions_xyzw(np.stack([np.eye(3), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], [[0, 0, -1], [0, 1, 0], [1, 0, 0]]]))
    for k in range(3):
        arrow = entity.arrows.add(shaft_length=0.85 * length_m, shaft_diameter=diameter_m, head_length=0.15 * length_m, head_diameter=3 * diameter_m)
        arrow.pose.orientation.x, arrow.pose.orientation.y, arrow.pose.orientation.z, arrow.pose.orientation.w = q[k]
        arrow.color.r, arrow.color.g, arrow.color.b, arrow.color.a = _AXIS_RGBA[k]


def add_wing(update, frame_id: str, entity_id: str, wing, rgba, metadata) -> None:
    """A wing's planform (triangles), leading edge (red) and outline in its wing frame."""
    R = wing.length_m
    vertices, triangles, le, te = wing_mesh(wing)
    e = update.entities.add(frame_id=frame_id, id=entity_id, frame_locked=True)
    for k, v in metadata:
        e.metadata.add(key=k, value=v)
    tri = e.triangles.add()
    tri.pose.orientation.w = 1.0
    for p in vertices:
        tri.points.add(x=p[0], y=p[1], z=p[2])
    tri.indices.extend(int(i) for i in triangles.ravel())
    tri.color.r, tri.color.g, tri.color.b, tri.color.a = rgba
    add_line(e, le, (1.0, 0.24, 0.24, 1.0), 0.012 * R)
    add_line(e, np.concatenate([le, te[::-1], le[:1]]), (0.9, 0.9, 0.9, 1.0), 0.004 * R)


def _mesh_update(run_id: str, wing, amplitude_rad: float, scale_m_per_N: float, wing_key=None) -> bytes:
    """The ``foxglove.SceneUpdate`` of the run's fixed geometry (see the module docstring).

    Each entity is its head (frame, id, frame lock, metadata: fields 2–6, which name the run and
    its force scale) and its primitives (fields 7 on: the same for every run of a wing and
    stroke amplitude, built once per process for ``wing_key``): deterministic serialization
    writes fields in number order, so the two serialized apart and joined are the message."""
    fr = frame_ids(run_id)
    R = wing.length_m
    meta = [("units", "m"), ("wing_length_m", repr(R)), ("force_scale_m_per_N", repr(scale_m_per_N))]
    heads = [(fr[f"{side}_wing"], f"{side}_wing", [("frame", f"wing W ({side}): x_w to the leading edge, y_w outboard along the span"), *meta]) for side in _SIDES]
    heads.append((fr["stroke_plane"], "stroke_plane", [("frame", "stroke plane S: x_s forward (roll), y_s right (pitch), z_s down (yaw)")]))
    heads.append(("lab", "lab_axes", [("frame", "lab L: x forward along the tank, y right, z down")]))
    tails = _mesh_primitives(wing_key, amplitude_rad) if wing_key is not None else _build_mesh_primitives(wing, amplitude_rad)
    entity_class = message_class("foxglove.SceneEntity")
    out = []
    for (frame_id, entity_id, metadata), tail in zip(heads, tails, strict=True):
        head = entity_class(frame_id=frame_id, id=entity_id, frame_locked=True)
        for k, v in metadata:
            head.metadata.add(key=k, value=v)
        body = head.SerializeToString(deterministic=True) + tail
        out.append(b"\x12" + varint(len(body)) + body)  # SceneUpdate.entities, field 2
    return b"".join(out)


_MESH_CACHE: dict = {}


def _mesh_primitives(wing_key, amplitude_rad: float) -> tuple[bytes, ...]:
    """:func:`_build_mesh_primitives` of the wing ``wing_key`` names (``_load_wing``), once per
    process for each wing file and amplitude."""
    key = (wing_key, float(amplitude_rad))
    if key not in _MESH_CACHE:
        if len(_MESH_CACHE) >= 64:
            _MESH_CACHE.clear()
        _MESH_CACHE[key] = _build_mesh_primitives(_WINGS[wing_key], amplitude_rad)
    return _MESH_CACHE[key]


def _build_mesh_primitives(wing, amplitude_rad: float) -> tuple[bytes, ...]:
    """The serialized primitives (``SceneEntity`` fields 7 on) of the mesh's entities: the right
    wing, the left wing, the stroke plane, the lab axes."""
    update = message_class(SCENE_UPDATE)()
    R = wing.length_m
    for side in _SIDES:
        add_wing(update, "", "", wing, _WING_RGBA[side], [])
    plane = update.entities.add()
    a = np.linspace(0.0, 2.0 * np.pi, 145)
    b = np.linspace(-amplitude_rad, amplitude_rad, 61)
    add_line(plane, R * np.stack([np.cos(a), np.sin(a), 0 * a], -1), (0.5, 0.5, 0.5, 1.0), 0.004 * R)
    for sign in (1.0, -1.0):  # the tip's stroke arcs, right then left wing
        add_line(plane, R * np.stack([np.sin(b), sign * np.cos(b), 0 * b], -1), (0.8, 0.8, 0.3, 1.0), 0.006 * R)
    add_axes(plane, 0.8 * R, 0.01 * R)
    add_axes(update.entities.add(), 0.3 * R, 0.01 * R)
    for e in update.entities:
        for f in ("frame_id", "id", "frame_locked"):
            e.ClearField(f)
    return tuple(e.SerializeToString(deterministic=True) for e in update.entities)


#: Wings loaded in this process: (path, device, inode, size, mtime) -> Wing.
_WINGS: dict = {}


def _load_wing(condition: dict):
    """(the run's wing, its key) — ``condition["wing"]``: a ``data/wings`` name or a path — or
    (None, None) when it does not load here. Read once per process for each version of its
    file (the key holds the file's identity, size and modification time)."""
    name = condition.get("wing")
    if not isinstance(name, str):
        return None, None
    from robowing.kinematics.config import InputError, resolve_data_path
    from robowing.rig.wing import load_wing

    try:
        path = resolve_data_path(name, "wings")
        st = os.stat(path)
        key = (str(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
        if key not in _WINGS:
            if len(_WINGS) >= 64:
                _WINGS.clear()
                _MESH_CACHE.clear()
            _WINGS[key] = load_wing(path)
        return _WINGS[key], key
    except (InputError, OSError, ValueError):
        return None, None


def _gather(blob: bytes, starts: np.ndarray, lengths: np.ndarray) -> bytes:
    """The byte ranges ``[starts[i], starts[i] + lengths[i])`` of ``blob``, concatenated in
    that order (one numpy gather instead of a slice per message)."""
    lengths = np.asarray(lengths, dtype=np.int64)
    if lengths.sum() == 0:
        return b""
    offsets = np.repeat(np.asarray(starts, dtype=np.int64) - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
    return np.frombuffer(blob, dtype=np.uint8)[offsets + np.arange(offsets.size)].tobytes()


def run_scene(run_id: str, t_s: np.ndarray, channels: dict, condition: dict, *, rate_hz: float = DISPLAY_RATE_HZ) -> list[SceneChannel]:
    """The 3-D channels of a run (empty when it lacks the ``kinematics/*`` channels)."""
    from robowing.kinematics.trajectory import wing_frames

    if any(k not in channels for k in _KINEMATICS) or len(t_s) == 0:
        return []
    rows = display_rows(t_s, rate_hz)
    t_ns = np.round(np.asarray(t_s, dtype=np.float64)[rows] * 1e9).astype(np.uint64)
    n = len(rows)
    phi = _stored(channels["kinematics/phi_rad"])[rows]
    psi = _stored(channels["kinematics/psi_rad"])[rows]
    R_SL = _stored(channels["kinematics/R_stroke_to_lab"])[rows].reshape(n, 3, 3)
    origin = _stored(channels["kinematics/origin_lab_m"])[rows].reshape(n, 3)
    z = np.zeros(n)
    R_WS = {side: wing_frames(side, phi, psi, z, z, z, z).R_wing_to_stroke for side in _SIDES}
    fr = frame_ids(run_id)
    base = {"run_id": run_id, "role": "scene", "display_rate_hz": repr(rate_hz)}

    # Transforms: world -> lab once (static), then per frame lab -> S -> each wing.
    parts = [transform_messages(np.zeros(1, np.uint64), "world", "lab", None, np.diag([1.0, -1.0, -1.0])[None])]
    parts.append(transform_messages(t_ns, "lab", fr["stroke_plane"], origin, R_SL))
    for side in _SIDES:
        parts.append(transform_messages(t_ns, fr["stroke_plane"], fr[f"{side}_wing"], None, R_WS[side]))
    # In time order, the frames of one instant together (Foxglove reads in log-time order).
    lengths = np.concatenate([p.lengths() for p in parts])
    times = np.concatenate([np.zeros(1, np.uint64)] + [t_ns] * (len(parts) - 1))
    blob = b"".join(p.tobytes() for p in parts)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    order = np.argsort(np.concatenate([[-1], np.tile(np.arange(n), len(parts) - 1)]), kind="stable")
    data = _gather(blob, starts[order], lengths[order])
    out = [SceneChannel(
        f"/{run_id}/3d/transforms", FRAME_TRANSFORM,
        base | {"frames": "world (z up) -> lab L (z down) -> stroke plane S -> right/left wing W (docs/frames.md)", "unit": "translation m; rotation unit quaternion x y z w"},
        times[order], data, lengths[order],
    )]  # fmt: skip

    wing, wing_key = _load_wing(condition)
    if wing is None:  # the frames only: the meshes and the arrows' anchor need the planform
        return out
    forces = {side: _stored(channels[f"{side}/measured/wrench_stroke"])[rows, :3] for side in _SIDES if f"{side}/measured/wrench_stroke" in channels}
    scale = force_arrow_scale_m_per_N(forces.values(), wing.length_m)
    mesh = _mesh_update(run_id, wing, float(np.max(np.abs(phi))), scale, wing_key)
    out.append(SceneChannel(f"/{run_id}/3d/wings", SCENE_UPDATE, base | {"unit": "m", "wing": wing.name}, np.zeros(1, np.uint64), mesh, np.array([len(mesh)])))
    if forces:
        r_ref = wing.r2_hat * wing.length_m
        update = Columns(n)
        for side, F in forces.items():
            tail = r_ref * R_WS[side][:, :, 1]
            update.message(2, arrow_entities(n, t_ns, fr["stroke_plane"], f"{side}_force", tail, scale * F, _WING_RGBA[side][:3] + (1.0,), wing.length_m))
        out.append(SceneChannel(
            f"/{run_id}/3d/forces", SCENE_UPDATE,
            base | {"unit": "arrow length m = force N x scale_m_per_N", "scale_m_per_N": repr(scale), "source": "<side>/measured/wrench_stroke [:3], stroke plane S",
                    "tail": "on the span axis at the radius of gyration r2_hat R"},
            t_ns, update.tobytes(), update.lengths(),
        ))  # fmt: skip
    return out
