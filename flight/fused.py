"""The free-flight model's right-hand side fused over both wings, every strip and every component.

``model.FlightModel.rhs_reference`` builds, for each wing, the rig's ``BladeMotion`` from the
state and calls the rig's force components one by one (``rig.translational``, ``rig.rotational``,
``rig.added_mass``, ``rig.induced_flow``, ``rig.wake``), then the body equations: a few hundred
numpy calls on arrays of ~80 strips, so a call costs its calls' overhead, not its flops. This
module evaluates the same equations (docs/flight.md, "Fused evaluation") in a few dozen calls,
from tables built once per model at the phases RK4 visits. What makes that possible is where the
body state enters. With ``z = [1, V, ω]`` (7,), V and ω the body's velocity and rate in B:

* **Strip flow: affine in z, separable in radius.** A strip at radius r sees
  ``u_c = v_W,x − r ω_W,z`` and ``u_n = v_W,z + r ω_W,x`` (``rig.blade``) with
  ``v_W = Rᵀ (V + ω × r_b)`` and ``ω_W = Rᵀ (ω + ω_W/B)``: so ``u = a·z + r (b·z)`` with the
  7-vectors a, b per wing, phase and component — four per wing and flow (``L``, (P, 7, M)). The
  hover induced flow and a frozen wake are phase-only offsets in a and b (``A`` and ``A + r B``
  in the wing frame), so each flow the components need is one more set of columns.
* **Strip loads back to the body: linear in five strip sums per wing.** The strip wrench in W is
  ``(ΣF_x, 0, ΣF_z, Σ r F_z, −Σ d F_z, −Σ r F_x)`` (``rig.strip_loads``); rotated to B by R and
  moved to O it is a fixed (phase-dependent) linear map ``G`` (P, 12, 6) of those sums.
  (Its rows for ΣF_x, ΣF_z are the columns of ``L`` for u_c, u_n: the strip's velocity and its
  force's lever are the same geometry.)
* **Added mass and the rigid-body terms: an exact quadratic in z.** The added-mass wrench
  (``rig.added_mass``) and the body equations' ``ω × V``, ``ω × (ω × S)``, ``ω × Jω``, ``2Cω``…
  are polynomials of degree two in z at a fixed phase; their acceleration response
  ``(M − G)⁻¹ (…)`` is read off ``rhs_reference`` itself by polarisation (28 evaluations per
  phase, at the states' scales) into ``Q`` (P, 28, 6) on the 28 products ``z_a z_b`` (a ≤ b).
  Gravity (``m g_B``, ``S × g_B``) is linear in ``g_B``, the third row of ``R_BE`` (``Gg``,
  (P, 3, 6)).

What stays per call is the nonlinear part only — speed, angle of attack, the coefficient set's
``lift_drag``, the centre of pressure, the rotational coefficient's edge switch — on one
(K, flows, 2 wings, N strips) array, plus a handful of matrix products. The tables are built
lazily on first use and cached on the model, keyed by everything they read (components, induced
velocity, the phase tables and the frozen wake, compared by identity), so a model whose fields
are replaced (``ensemble.stacked_model``, ``FlightModel._still_body_induced_velocity``) gets new
ones. A per-row phase index (the ensemble's stacked tables, a Jacobian over phases) gathers the
tables row by row.

The result equals ``rhs_reference`` / ``aero_wrench_reference`` to rounding
(tests/test_flight_fused.py: ≤ 1e-12 of each wrench's and acceleration's scale on random states,
every component set, induced flow, frozen wake, measured kinematics, a wing outline, stacked
controls).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robowing.kinematics.trajectory import SIDES

__all__ = ["FusedTables", "fused_tables", "fused_rhs", "fused_aero_wrench", "QUAD_PAIRS"]

#: The 28 products ``z_a z_b`` (a ≤ b) of ``z = [1, V, ω]`` the quadratic tables act on.
QUAD_PAIRS = np.triu_indices(7)
_IU, _JU = QUAD_PAIRS

# R_BE of a unit quaternion (w, x, y, z) as I + Σ T[ab] q_a q_b (kinematics.frames.quat_to_matrix).
_W, _X, _Y, _Z = range(4)
_TQ = np.zeros((16, 9))
for (a, b, row, sgn) in (
    (_Y, _Y, 0, -2), (_Z, _Z, 0, -2), (_X, _Y, 1, 2), (_W, _Z, 1, -2), (_X, _Z, 2, 2), (_W, _Y, 2, 2),
    (_X, _Y, 3, 2), (_W, _Z, 3, 2), (_X, _X, 4, -2), (_Z, _Z, 4, -2), (_Y, _Z, 5, 2), (_W, _X, 5, -2),
    (_X, _Z, 6, 2), (_W, _Y, 6, -2), (_Y, _Z, 7, 2), (_W, _X, 7, 2), (_X, _X, 8, -2), (_Y, _Y, 8, -2),
):  # fmt: skip
    _TQ[4 * a + b, row] += sgn
_I9 = np.eye(3).reshape(9)
# q̇ = ½ q ⊗ (0, ω): the quaternion rate of FlightModel.rhs_reference, on the products q_a ω_b.
_TQD = np.zeros((12, 4))
for (a, b, row, sgn) in (
    (_X, 0, 0, -0.5), (_Y, 1, 0, -0.5), (_Z, 2, 0, -0.5),
    (_W, 0, 1, 0.5), (_Y, 2, 1, 0.5), (_Z, 1, 1, -0.5),
    (_W, 1, 2, 0.5), (_Z, 0, 2, 0.5), (_X, 2, 2, -0.5),
    (_W, 2, 3, 0.5), (_X, 1, 3, 0.5), (_Y, 0, 3, -0.5),
):  # fmt: skip
    _TQD[3 * a + b, row] = sgn


@dataclass(frozen=True)
class FusedTables:
    """One model's tables for the fused evaluation (module docstring), P the model's table rows.

    ``L`` (P, 7, M) the affine flow coefficients: columns ``((f·2 + c)·2 + t)·2 + s`` for flow f,
    component c (0: u_c, 1: −u_n), term t (0: a, 1: b, the part times r), side s
    (``kinematics.trajectory.SIDES``), then 2 columns ``α̇ = −ω_W,y`` per side; ``flows`` each
    flow's weight in the translational sum (+1, −1 or 0) and whether the rotational force reads
    it; ``G`` (P, 12, 6) strip sums ``(q·2 + s)·2 + m`` (q: F_x, F_z, d F_z; m: Σ, Σ r) to the
    wrench about O in B, or (``kind`` "rhs") to the acceleration ``(M − G)⁻¹`` of it; ``Q``
    (P, 28, 6) on ``z_a z_b`` (:data:`QUAD_PAIRS`): the added-mass wrench (kind "aero") or the
    acceleration of the added mass and rigid-body terms ("rhs"); ``Gg`` (P, 3, 6) the
    acceleration per unit third row of R_BE (g included; "rhs" only, None without gravity).
    ``sources``: what the tables were built from, for the cache's identity check.
    """

    kind: str
    key: tuple
    sources: tuple
    L: np.ndarray | None
    flows: tuple
    G: np.ndarray | None
    Q: np.ndarray | None
    Gg: np.ndarray | None
    r: np.ndarray
    r_sums: np.ndarray
    k_tr: np.ndarray
    rot_le: np.ndarray
    rot_te: np.ndarray
    x0_chord: np.ndarray
    chord: np.ndarray


def _sources(model) -> tuple:
    return (model._R, model._w, model._wd, model.mass_matrix_inv, model.wake_flow, model.S, model.J, model.C, model.H, model.Sd, model.Sdd, model.cs)


def _key(model) -> tuple:
    return (tuple(model.components), float(model.induced_velocity_m_s), float(model.g_m_s2), float(model.rho))


def fused_tables(model, kind: str) -> FusedTables:
    """The model's :class:`FusedTables` of ``kind`` ("rhs" or "aero"), built on first use and
    rebuilt when anything they read has changed."""
    owner, cache = model.__dict__.get("_fused_cache", (None, None))
    if owner != id(model):  # none yet, or a copy's (copy.copy shares the dict)
        cache = {}
        model._fused_cache = (id(model), cache)
    t = cache.get(kind)
    src = _sources(model)
    if t is not None and t.key == _key(model) and len(t.sources) == len(src) and all(a is b for a, b in zip(t.sources, src)):
        return t
    t = _build(model, kind, src)
    cache[kind] = t
    return t


def _flow_plan(model) -> tuple:
    """The flows the components need, each ``(induced, wake, tr_weight, rotational)``."""
    comps = model.components
    tr, rot, induced, wake = "translational" in comps, "rotational" in comps, "induced_flow" in comps, model.wake_flow is not None
    tr_like = tr or induced or wake
    flows = []
    if tr_like:
        flows.append([induced, wake, 1.0, rot and not (induced or wake)])
    if (rot or (tr_like and not tr)) and (induced or wake or not tr_like):
        # the plain flow, apart from the final one: the rotational force reads it, and without
        # the translational component the induced/wake parts are T(final) − T(plain).
        flows.append([False, False, -1.0 if (tr_like and not tr) else 0.0, rot])
    return tuple(tuple(f) for f in flows)


def _build(model, kind: str, src: tuple) -> FusedTables:
    P = model._R.shape[1]
    r_b = model.body.hinge_body_m
    strips = model.strips
    r = np.asarray(strips.r_m, dtype=float)
    chord, width = np.asarray(strips.chord_m, float), np.asarray(strips.width_m, float)
    x0 = model.x0_hat
    flows = _flow_plan(model)
    L = G = None
    if flows:
        nf = len(flows)
        L = np.zeros((P, 7, nf * 8 + 2))
        Lv = L.reshape(P, 7, -1)
        col = lambda f, c, t, s: ((f * 2 + c) * 2 + t) * 2 + s  # noqa: E731
        G = np.zeros((P, 12, 6))
        n_B = model._stroke_normal_B
        for s, side in enumerate(SIDES):
            R, wr = model._R[s], model._w[s]  # (P,3,3) R_wing_to_body, (P,3) ω_W/B in B
            c = [R[:, :, i] for i in range(3)]  # the wing's axes in B
            lv = [np.concatenate([np.zeros((P, 1)), ci, np.cross(r_b, ci)], axis=1) for ci in c]  # v_W,i = lv_i·z
            lw = [np.concatenate([np.einsum("pi,pi->p", ci, wr)[:, None], np.zeros((P, 3)), ci], axis=1) for ci in c]  # ω_W,i
            for f, (induced, wake, _, _) in enumerate(flows):
                a_c, b_c, a_m, b_m = lv[0].copy(), -lw[2], -lv[2], -lw[0].copy()
                if induced:  # the uniform downwash v_i n_B, seen in W: u − A
                    A = model.induced_velocity_m_s * np.stack([ci @ n_B for ci in c], axis=1)
                    a_c[:, 0] -= A[:, 0]
                    a_m[:, 0] += A[:, 2]
                if wake:  # the wake's A + r B in W (model.wake_flow)
                    Aw, Bw = (np.asarray(x, dtype=float) for x in model.wake_flow[side])
                    a_c[:, 0] -= Aw[:, 0]
                    b_c = b_c.copy()
                    b_c[:, 0] -= Bw[:, 0]
                    a_m[:, 0] += Aw[:, 2]
                    b_m[:, 0] += Bw[:, 2]
                for cc, tt, v in ((0, 0, a_c), (0, 1, b_c), (1, 0, a_m), (1, 1, b_m)):
                    Lv[:, :, col(f, cc, tt, s)] = v
            Lv[:, :, nf * 8 + s] = -lw[1]  # α̇ = −ω_W,y (rig.rotational)
            # strip sums (q, s, m) -> wrench about O in B: F_B = c0 ΣF_x + c2 ΣF_z,
            # τ_O = c0 ΣrF_z − c1 ΣdF_z − c2 ΣrF_x + r_b × F_B
            g = lambda q, m: (q * 2 + s) * 2 + m  # noqa: E731
            G[:, g(0, 0), :3], G[:, g(0, 0), 3:] = c[0], np.cross(r_b, c[0])
            G[:, g(0, 1), 3:] = -c[2]
            G[:, g(1, 0), :3], G[:, g(1, 0), 3:] = c[2], np.cross(r_b, c[2])
            G[:, g(1, 1), 3:] = c[0]
            G[:, g(2, 0), 3:] = -c[1]
    quad_comps = tuple(x for x in model.components if x == "added_mass")
    Gg = None
    if kind == "rhs":
        MinvT = np.swapaxes(model.mass_matrix_inv, 1, 2)
        if G is not None:
            G = G @ MinvT
        Q = _polarise(model, P, lambda j, V, w: _reference_acc(model, j, V, w, quad_comps))
        if model.g_m_s2 != 0.0:
            Gg = np.zeros((P, 3, 6))
            Gg[:, :, :3] = model.mass_kg * np.eye(3)
            Gg[:, :, 3:] = np.swapaxes(_skew(model.S), 1, 2)  # S × g_B = [S]× g_B
            Gg = model.g_m_s2 * (Gg @ MinvT)
    else:
        Q = _polarise(model, P, lambda j, V, w: model.aero_wrench_reference(j, V, w, components=quad_comps, wake=False)) if quad_comps else None
    c_rot = model.c_rot
    from robowing.rig.rotational import trailing_edge_rotational_coefficient

    c_te = trailing_edge_rotational_coefficient(c_rot, x0)
    rho = model.rho
    return FusedTables(
        kind=kind,
        key=_key(model),
        sources=src,
        L=L,
        flows=flows,
        G=G,
        Q=Q,
        Gg=Gg,
        r=r,
        r_sums=np.stack([np.ones_like(r), r], axis=1),
        k_tr=(0.5 * rho) * (chord * width),
        rot_le=np.broadcast_to((c_rot * rho) * (chord**2 * width), r.shape).copy(),
        rot_te=np.broadcast_to((c_te * rho) * (chord**2 * width), r.shape).copy(),
        x0_chord=np.broadcast_to(x0, r.shape).astype(float),
        chord=chord,
    )


def _skew(v) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _reference_acc(model, j, V, w, comps) -> np.ndarray:
    """(K,6) [V̇, ω̇] of ``rhs_reference`` without gravity and with only ``comps``."""
    K = V.shape[0]
    X = np.zeros((K, 13))
    X[:, 3] = 1.0
    X[:, 7:10], X[:, 10:13] = V, w
    return model.rhs_reference(j, X, components=comps, gravity=False, wake=False)[:, 7:13]


def _polarise(model, P: int, f, chunk: int = 2048) -> np.ndarray:
    """(P, 28, 6) coefficients ``c_ab`` with ``f(j, V, ω) = Σ_{a≤b} c_ab z_a z_b`` at each row j,
    for an ``f`` that is a polynomial of degree two in ``z = [1, V, ω]``: f at ``z = e_0``,
    ``e_0 ± s_a e_a`` and ``e_0 + s_a e_a + s_b e_b`` (s the states' scales, so that no term
    swamps another), then exact algebra."""
    U, n = model.reference_speed_m_s, model.freq_hz
    s = np.array([1.0, U, U, U, 2 * np.pi * n, 2 * np.pi * n, 2 * np.pi * n])
    pts = [np.zeros(7)]
    for a in range(1, 7):
        for sg in (1.0, -1.0):
            y = np.zeros(7)
            y[a] = sg
            pts.append(y)
    pairs = [(a, b) for a in range(1, 7) for b in range(a + 1, 7)]
    for a, b in pairs:
        y = np.zeros(7)
        y[a] = y[b] = 1.0
        pts.append(y)
    Y = np.array(pts)  # (28, 7) in scaled units, column 0 unused
    n_pts = Y.shape[0]
    out = np.empty((P, 28, 6))
    pos = {(a, b): k for k, (a, b) in enumerate(zip(_IU, _JU))}
    for p0 in range(0, P, chunk):
        rows = np.arange(p0, min(P, p0 + chunk))
        j = np.repeat(rows, n_pts)
        Z = np.tile(Y * s, (rows.size, 1))
        F = f(j, Z[:, 1:4], Z[:, 4:7]).reshape(rows.size, n_pts, 6)
        c00 = F[:, 0]
        c0 = np.zeros((rows.size, 7, 6))
        cd = np.zeros((rows.size, 7, 6))
        for a in range(1, 7):
            fp, fm = F[:, 2 * a - 1], F[:, 2 * a]
            c0[:, a] = 0.5 * (fp - fm)
            cd[:, a] = 0.5 * (fp + fm) - c00
        blk = out[rows]
        blk[:, pos[(0, 0)]] = c00
        for a in range(1, 7):
            blk[:, pos[(0, a)]] = c0[:, a] / s[a]
            blk[:, pos[(a, a)]] = cd[:, a] / (s[a] * s[a])
        for k, (a, b) in enumerate(pairs):
            fab = F[:, 13 + k]
            blk[:, pos[(a, b)]] = (fab - c00 - c0[:, a] - c0[:, b] - cd[:, a] - cd[:, b]) / (s[a] * s[b])
        out[rows] = blk
    return out


def _strip_sums(t: FusedTables, lin: np.ndarray, model) -> np.ndarray:
    """(K,12) the strip sums (:class:`FusedTables` ``G``'s rows) from the affine terms ``lin``."""
    K = lin.shape[0]
    nf = len(t.flows)
    ab = lin[:, : nf * 8].reshape(K, nf, 2, 2, 2, 1)
    u = ab[:, :, :, 0] + ab[:, :, :, 1] * t.r  # (K, nf, 2: u_c, −u_n, 2 sides, N)
    uc, mn = u[:, :, 0], u[:, :, 1]
    speed = uc * uc
    speed += mn * mn
    np.sqrt(speed, out=speed)  # not np.hypot (rig.translational.strip_flow)
    alpha = np.arctan2(mn, uc)  # rig.translational.angle_of_attack: atan2(−u_n, u_c)
    d = t.x0_chord - model.wing.cop_chord_fraction(alpha)
    d *= t.chord  # BladeMotion.chord_offset
    buf = np.zeros((K, 3, 2, t.r.size))
    for f, (_, _, w_tr, rot) in enumerate(t.flows):
        if w_tr != 0.0:
            cl, cd = model.cs.lift_drag(alpha[:, f])
            k = speed[:, f] * t.k_tr
            if w_tr < 0.0:
                k = -k
            # rig.translational: F_x = k (−C_L u_n − C_D u_c), F_z = k (C_L u_c − C_D u_n)
            buf[:, 0] += k * (cl * mn[:, f] - cd * uc[:, f])
            Fz = k * (cl * uc[:, f] + cd * mn[:, f])
            buf[:, 1] += Fz
            buf[:, 2] += d[:, f] * Fz
        if rot:  # rig.rotational: C ρ U α̇ c² dr along z_w, C by the edge the flow meets first
            a_dot = lin[:, nf * 8 : nf * 8 + 2, None]
            Fz = np.where(uc[:, f] >= 0.0, t.rot_le, t.rot_te) * speed[:, f] * a_dot
            buf[:, 1] += Fz
            buf[:, 2] += d[:, f] * Fz
    return (buf @ t.r_sums).reshape(K, 12)


def _z(X, cols=slice(7, 13)) -> np.ndarray:
    K = X.shape[0]
    z = np.empty((K, 7))
    z[:, 0] = 1.0
    z[:, 1:] = X[:, cols]
    return z


def _apply(z_or_feat, table, j, scalar: bool):
    return z_or_feat @ table[j] if scalar else np.einsum("ka,kab->kb", z_or_feat, table[j])


def _quad(z) -> np.ndarray:
    return z[:, _IU] * z[:, _JU]


def fused_aero_wrench(model, j, V_body, omega_body) -> np.ndarray:
    """(K,6) ``FlightModel.aero_wrench_reference`` (both wings, about O in B, zero body
    acceleration) from the fused tables."""
    t = fused_tables(model, "aero")
    V = np.atleast_2d(V_body)
    w = np.atleast_2d(omega_body)
    K = max(V.shape[0], w.shape[0], np.size(j))
    z = np.empty((K, 7))
    z[:, 0] = 1.0
    z[:, 1:4], z[:, 4:7] = V, w
    scalar = np.ndim(j) == 0
    out = np.zeros((K, 6))
    if t.L is not None:
        out += _apply(_strip_sums(t, _apply(z, t.L, j, scalar), model), t.G, j, scalar)
    if t.Q is not None:
        out += _apply(_quad(z), t.Q, j, scalar)
    return out


def fused_rhs(model, j, X) -> np.ndarray:
    """(K,13) ``FlightModel.rhs_reference`` from the fused tables."""
    t = fused_tables(model, "rhs")
    X = np.atleast_2d(X)
    K = X.shape[0]
    scalar = np.ndim(j) == 0
    z = _z(X)
    acc = _apply(_quad(z), t.Q, j, scalar)
    if t.L is not None:
        acc += _apply(_strip_sums(t, _apply(z, t.L, j, scalar), model), t.G, j, scalar)
    q = X[:, 3:7]
    qn = q / np.sqrt(np.einsum("ki,ki->k", q, q))[:, None]
    R_BE = (qn[:, :, None] * qn[:, None, :]).reshape(K, 16) @ _TQ
    R_BE += _I9
    if t.Gg is not None:
        acc += _apply(R_BE[:, 6:9], t.Gg, j, scalar)
    out = np.empty((K, 13))
    out[:, :3] = np.einsum("kij,kj->ki", R_BE.reshape(K, 3, 3), X[:, 7:10])
    out[:, 3:7] = (q[:, :, None] * X[:, None, 10:13]).reshape(K, 12) @ _TQD
    out[:, 7:] = acc
    return out
