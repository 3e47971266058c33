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
* **Strip loads back to the body: linear in six strip sums per wing.** The strip wrench in W is
  ``(ΣF_x, 0, ΣF_z, Σ r F_z, −Σ d F_z, −Σ r F_x)`` (``rig.strip_loads``); rotated to B by R and
  moved to O it is a fixed (phase-dependent) linear map of the sums of F_x, F_z, d F_z and their
  r-moments. (Its rows for ΣF_x, ΣF_z are the columns of ``L`` for u_c, u_n: the strip's velocity
  and its force's lever are the same geometry.)
* **Added mass and the rigid-body terms: an exact quadratic in z.** The added-mass wrench
  (``rig.added_mass``) and the body equations' ``ω × V``, ``ω × (ω × S)``, ``ω × Jω``, ``2Cω``…
  are polynomials of degree two in z at a fixed phase. :func:`_quadratic_loads` writes them out
  term by term as quadratic forms (7×7 per output; products of the affine forms above), a
  second formulation of the rig's ``added_mass_wrench`` and the reference's body equations.
* **Gravity** (``m g_B``, ``S × g_B``) is linear in ``g_B``, the third row of ``R_BE``.

Every load is then linear in one feature vector per state — the 28 products ``z_a z_b``, the
strip sums, ``g_B`` — and the acceleration is that vector times one table ``T[j]`` with
``(M − G)⁻¹`` folded in. What stays per call is the nonlinear part only — speed, angle of attack,
the coefficient set's ``C_L``, ``C_D``, the centre of pressure, the rotational coefficient's edge
switch — on whole (K, flows, 2 wings, N strips) arrays, plus a handful of matrix products: ~50
numpy calls instead of ~400. The tables are built on first use and cached on the model, keyed by
what they read (components, induced velocity, the phase tables, the mass matrix and the frozen
wake, compared by identity), so a model whose fields are replaced (``ensemble.stacked_model``'s
copies, ``FlightModel._still_body_induced_velocity``) gets new ones. A per-row phase index (the
ensemble's stacked flights, a Jacobian over phases) gathers compact tables row by row; a phase
shared by the batch (every RK4 stage) uses the forms built for it (:func:`_scalar_tables`).

Nothing is fused away: ``aero_wrench(per_component=True)`` and the reference path stay, and every
feature (``--aero``, the induced flow, ``--wake frozen``, ``--kinematics measured``,
``--wing-shape``, stacked controls) runs through the fused path; a coefficient set other than the
two written out here (:func:`_folded_coefficients`) is called through its own ``lift_drag``.

The result equals ``rhs_reference`` / ``aero_wrench_reference`` to rounding
(tests/test_flight_fused.py: ≤ 1e-12 of each wrench's and acceleration's scale on random states,
every component set, induced flow, frozen wake, measured kinematics, a wing outline, stacked
controls).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robowing.kinematics.frames import LEVI_CIVITA as _EPS
from robowing.kinematics.trajectory import SIDES

__all__ = ["FusedTables", "fused_tables", "fused_rhs", "fused_aero_wrench", "QUAD_PAIRS"]

#: The 28 products ``z_a z_b`` (a ≤ b) of ``z = [1, V, ω]`` the quadratic forms act on.
QUAD_PAIRS = np.triu_indices(7)
_IU, _JU = QUAD_PAIRS

# R_BE of a quaternion q (w, x, y, z) (kinematics.frames.quat_to_matrix, which normalises it):
# R = I + Σ T[ab] q_a q_b / |q|², T (16, 9) row-major.
_W, _X, _Y, _Z = range(4)
_TQ = np.zeros((16, 9))
for (a, b, row, sgn) in (
    (_Y, _Y, 0, -2), (_Z, _Z, 0, -2), (_X, _Y, 1, 2), (_W, _Z, 1, -2), (_X, _Z, 2, 2), (_W, _Y, 2, 2),
    (_X, _Y, 3, 2), (_W, _Z, 3, 2), (_X, _X, 4, -2), (_Z, _Z, 4, -2), (_Y, _Z, 5, 2), (_W, _X, 5, -2),
    (_X, _Z, 6, 2), (_W, _Y, 6, -2), (_Y, _Z, 7, 2), (_W, _X, 7, 2), (_X, _X, 8, -2), (_Y, _Y, 8, -2),
):  # fmt: skip
    _TQ[4 * a + b, row] += sgn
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

    ``L`` (P, 7, M) the affine flow coefficients (None without strip components): columns
    ``((f·2 + c)·2 + s)·2 + t`` for flow f, component c (0: −u_n, 1: u_c), side s
    (``kinematics.trajectory.SIDES``), term t (0: a, 1: b, the part times r), then 2 columns
    ``α̇ = −ω_W,y`` per side; ``flows`` per flow ``(induced, wake, weight in the translational
    sum: +1, −1 or 0, read by the rotational force)``; ``T`` (P, 28 [+ 12] [+ 3], 6) from the
    features — the products ``z_a z_b`` (:data:`QUAD_PAIRS`), the strip sums ``(q·2 + s)·2 + m``
    (q: F_x, F_z, d F_z; m: Σ, Σ r), the third row of R_BE less e_z (with ``gravity``) — to the
    aerodynamic wrench about O in B [N, N·m] (``kind`` "aero": the added mass and the strips) or
    to the body's acceleration [V̇, ω̇] in B [m/s², rad/s²] ("rhs": ``(M − G)⁻¹`` of the
    aerodynamic, rigid-body and gravity loads). ``lazy``: the shared-phase forms
    (:func:`_scalar_tables`); ``sources``, ``key``: what the tables were built from, for the
    cache's checks; the rest are per-strip constants (N,) or (1, 1, 2, N) [SI].
    """

    kind: str
    key: tuple
    sources: tuple
    L: np.ndarray | None
    flows: tuple
    T: np.ndarray
    gravity: bool
    lazy: dict
    tr_weights: np.ndarray | None
    rot_flow: int | None
    r: np.ndarray
    r12: np.ndarray
    r_sums: np.ndarray
    k_tr: np.ndarray
    rot_le: np.ndarray
    rot_te: np.ndarray
    x0_half_chord: np.ndarray
    cop_const_chord: np.ndarray
    cop_slope_chord: np.ndarray
    cs: object
    coefficients: object


def _sources(model) -> tuple:
    return (model._R, model._w, model._wd, model.mass_matrix_inv, model.wake_flow, model.S, model.J, model.C, model.H, model.Sd, model.Sdd, model.cs)


def _key(model) -> tuple:
    return (model.components, model.induced_velocity_m_s)


def fused_tables(model, kind: str) -> FusedTables:
    """The model's :class:`FusedTables` of ``kind`` ("rhs" or "aero"), built on first use and
    rebuilt when anything they read has changed (a copy of the model builds its own)."""
    owner, cache = model.__dict__.get("_fused_cache", (None, None))
    if owner != id(model):  # none yet, or a copy's (copy.copy shares the dict)
        cache = {}
        model._fused_cache = (id(model), cache)
    t = cache.get(kind)
    if t is not None:
        src = t.sources
        # the fields a model's users replace (stacked_model copies; the induced-flow search
        # changes components and velocity) are checked on every call; all on a rebuild
        key = t.key
        if src[0] is model._R and src[3] is model.mass_matrix_inv and src[4] is model.wake_flow and key[0] is model.components and key[1] == model.induced_velocity_m_s:
            return t
    src = _sources(model)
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
    # Per side, the affine forms (P,3,7) of the hinge velocity and the wing rate in W:
    # v_W,i = c_i·(V + ω × r_b) = c_i·V + ω·(r_b × c_i), ω_W,i = c_i·(ω + ω_W/B), c_i = R e_i.
    lv_all, lw_all = [], []
    for s in range(2):
        Rt = np.swapaxes(model._R[s], 1, 2)  # Rt[p, i] = c_i
        lv = np.zeros((P, 3, 7))
        lv[:, :, 1:4] = Rt
        lv[:, :, 4:7] = _cross_const(r_b, Rt)
        lw = np.zeros((P, 3, 7))
        lw[:, :, 0] = np.einsum("pik,pk->pi", Rt, model._w[s])
        lw[:, :, 4:7] = Rt
        lv_all.append(lv)
        lw_all.append(lw)
    L = G = None
    if flows:
        nf = len(flows)
        L = np.zeros((P, 7, nf * 8 + 2))
        Lv = L.reshape(P, 7, -1)
        col = lambda f, c, t, s: ((f * 2 + c) * 2 + s) * 2 + t  # noqa: E731  (c: 0 −u_n, 1 u_c)
        G = np.zeros((P, 12, 6))
        n_B = model._stroke_normal_B
        for s, side in enumerate(SIDES):
            c = [model._R[s][:, :, i] for i in range(3)]  # the wing's axes in B
            lv, lw = lv_all[s], lw_all[s]
            lv, lw = [lv[:, i] for i in range(3)], [lw[:, i] for i in range(3)]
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
                for cc, tt, v in ((1, 0, a_c), (1, 1, b_c), (0, 0, a_m), (0, 1, b_m)):
                    Lv[:, :, col(f, cc, tt, s)] = v
            Lv[:, :, nf * 8 + s] = -lw[1]  # α̇ = −ω_W,y (rig.rotational)
            # strip sums -> wrench about O in B: F_B = c0 ΣF_x + c2 ΣF_z,
            # τ_O = c0 ΣrF_z − c1 ΣdF_z − c2 ΣrF_x + r_b × F_B; rows (q, s, m) for q = F_x, F_z,
            # d F_z and m = Σ, Σ r
            g = lambda q, m: (q * 2 + s) * 2 + m  # noqa: E731
            G[:, g(0, 0), :3], G[:, g(0, 0), 3:] = c[0], _cross_const(r_b, c[0])
            G[:, g(0, 1), 3:] = -c[2]
            G[:, g(1, 0), :3], G[:, g(1, 0), 3:] = c[2], _cross_const(r_b, c[2])
            G[:, g(1, 1), 3:] = c[0]
            G[:, g(2, 0), 3:] = -c[1]
    Qam, Qin = _quadratic_loads(model, P, lv_all, lw_all, model.components, rigid_body=kind == "rhs")
    Gg = None
    if kind == "rhs":
        MinvT = np.swapaxes(model.mass_matrix_inv, 1, 2)
        if G is not None:
            G = G @ MinvT
        Q = _compress(((Qin if Qam is None else Qin + Qam).reshape(P, 49, 6) @ MinvT).reshape(P, 7, 7, 6))
        if model.g_m_s2 != 0.0:
            Gg = np.zeros((P, 3, 6))
            Gg[:, :, :3] = model.mass_kg * np.eye(3)
            Gg[:, :, 3:] = np.swapaxes(_skew(model.S), 1, 2)  # S × g_B = [S]× g_B
            Gg = model.g_m_s2 * (Gg @ MinvT)
    else:
        Q = None if Qam is None else _compress(Qam)
    Q = np.zeros((P, 28, 6)) if Q is None else Q
    if Gg is not None:
        Q[:, 0] += Gg[:, 2]  # R_BE's third row is e_z + (what the features hold); pair (0, 0) first
    T = np.concatenate([x for x in (Q, G, Gg) if x is not None], axis=1)
    c_rot = model.c_rot
    from robowing.rig.rotational import trailing_edge_rotational_coefficient

    c_te = trailing_edge_rotational_coefficient(c_rot, x0)
    rho = model.rho
    slope = (model.wing.cop_chord_fraction_at_90deg - model.wing.cop_chord_fraction_at_0deg) / (np.pi / 2)
    N = r.size
    r12 = np.stack([np.ones_like(r), r])  # u = a + r b
    per_strip = lambda x: np.broadcast_to(x, (1, 1, 2, N)).copy()  # noqa: E731  (the arrays' own shape for one state)
    return FusedTables(
        kind=kind,
        key=_key(model),
        sources=src,
        L=L,
        flows=flows,
        T=T,
        gravity=Gg is not None,
        lazy={},
        tr_weights=None if all(f[2] == 1.0 for f in flows) else np.array([f[2] for f in flows])[None, :, None, None],
        rot_flow=next((i for i, f in enumerate(flows) if f[3]), None),
        r=r,
        r12=r12,
        r_sums=np.ascontiguousarray(r12.T),
        k_tr=per_strip((0.5 * rho) * (chord * width)),
        rot_le=per_strip((c_rot * rho) * (chord**2 * width))[0],
        rot_te=per_strip((c_te * rho) * (chord**2 * width))[0],
        # Wing.cop_chord_fraction: ξ = ½ + sign(off) ((ξ0 − ½ + k π/2) − k |off|), k = (ξ90 − ξ0)/(π/2)
        x0_half_chord=per_strip((np.broadcast_to(x0, r.shape) - 0.5) * chord),
        cop_const_chord=per_strip((model.wing.cop_chord_fraction_at_0deg - 0.5 + slope * np.pi / 2) * chord),
        cop_slope_chord=per_strip(slope * chord),
        cs=model.cs,
        coefficients=_folded_coefficients(model.cs),
    )


def _skew(v) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out




def _outer(x, y) -> np.ndarray:
    """The quadratic form (…,7,7) of the product of two affine forms (…,7) on z."""
    return x[..., :, None] * y[..., None, :]


def _embed(x) -> np.ndarray:
    """An affine form (…,7) as a quadratic one (z_0 = 1)."""
    out = np.zeros(x.shape + (7,))
    out[..., 0, :] = x
    return out


def _rigid_body_quadratic(model, P: int) -> np.ndarray:
    """(P,7,7,6) the quadratic form on z of the body equations' velocity terms
    (:func:`_quadratic_loads`)."""
    S, Sd, Sdd, J, C, H, m = model.S, model.Sd, model.Sdd, model.J, model.C, model.H, model.mass_kg
    Qin = np.zeros((P, 7, 7, 6))
    iV, iw = slice(1, 4), slice(4, 7)
    Qin[:, iw, iV, :3] -= m * np.transpose(_EPS, (1, 2, 0))  # −m ω × V: ε_iab ω_a V_b
    for i in range(3):  # −ω × (ω × S) = −ω (ω·S) + S |ω|²
        Qin[:, 4 + i, iw, i] -= S
        for a in range(3):
            Qin[:, 4 + a, 4 + a, i] += S[:, i]
    Qin[:, 0, iw, :3] -= 2.0 * np.einsum("iab,pb->pai", _EPS, Sd)  # −2 ω × Ṡ
    Qin[:, 0, 0, :3] -= Sdd
    for i in range(3):  # −S × (ω × V) = −ω (S·V) + V (S·ω)
        Qin[:, 4 + i, iV, 3 + i] -= S
        Qin[:, iw, 1 + i, 3 + i] += S
    Qin[:, iw, iw, 3:] -= np.einsum("iab,pbc->paci", _EPS, J)  # −ω × J ω
    Qin[:, 0, iw, 3:] -= 2.0 * np.swapaxes(C, 1, 2)  # −2 C ω
    Qin[:, 0, 0, 3:] -= H
    return Qin


def _quadratic_loads(model, P: int, lv, lw, comps, rigid_body: bool = True) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(added mass (P,7,7,6) or None, rigid-body terms (P,7,7,6)): the quadratic forms on z of the
    added-mass wrench (``rig.added_mass``, both wings, about O in B) and of the body equations'
    velocity terms (``FlightModel.rhs_reference``: ``F − m ω × V − ω × (ω × S) − 2 ω × Ṡ − S̈``,
    ``τ − S × (ω × V) − ω × J ω − 2 C ω − H``), written out term by term in the algebra of forms.
    ``lv``, ``lw``: per side, the affine forms (P,3,7) of the wing-frame hinge velocity and wing
    rate (:func:`_build`); ``rigid_body`` False: the added mass alone (None for the other)."""
    Qin = _rigid_body_quadratic(model, P) if rigid_body else None
    if "added_mass" not in comps:
        return None, Qin
    from robowing.rig.added_mass import added_mass_sums
    from robowing.rig.blade import BladeMotion

    iV, iw = slice(1, 4), slice(4, 7)
    st = model.strips
    z3 = np.zeros((1, 3))
    S0, Sr, Sdm, Srr, Srd, Sddm, I_a = added_mass_sums(BladeMotion(z3, z3, z3, z3, st.r_m, st.chord_m, st.width_m, model.x0_hat), model.rho)
    r_b = model.body.hinge_body_m
    Lh = np.zeros((3, 7))  # v_H = V + ω × r_b: (ω × r_b)_b = ε_bcd ω_c r_d
    Lh[:, iV] = np.eye(3)
    Lh[:, iw] = np.einsum("bcd,d->bc", _EPS, r_b)
    eps_lh = np.einsum("abk,bm->kam", _EPS, Lh).reshape(3, 21)  # (k, a·m): Rt (p,i,k) @ it -> (p,i,a,m)
    Qam = np.zeros((P, 7, 7, 6))
    for s in range(2):
        R = model._R[s]
        Rt = np.swapaxes(R, 1, 2)  # Rt[p, i] = c_i, the wing's axis i in B
        wd = model._wd[s]
        vW, wW = lv[s], lw[s]
        wdW = np.concatenate([np.einsum("pik,pk->pi", Rt, wd)[:, :, None], np.zeros((P, 3, 3)), -_cross_rows(Rt, model._w[s])], axis=2)  # Rᵀ(ω̇_W/B + ω × ω_W/B)
        aW = np.zeros((P, 3, 7, 7))  # Rᵀ (ω × v_H): c_i · (ω × v_H) = ε_abk ω_a v_H,b c_ik
        aW[:, :, iw, :] = (Rt @ eps_lh).reshape(P, 3, 3, 7)  # (p, i, a, m)
        wx, wy, wz = wW[:, 0], wW[:, 1], wW[:, 2]
        Vx, Vy, Vz = vW[:, 0], vW[:, 1], vW[:, 2]
        A_n = aW[:, 2] + _outer(Vx, wy) - _outer(Vy, wx)
        Pf = Vz * S0 + wx * Sr - wy * Sdm
        Pr = Vz * Sr + wx * Srr - wy * Srd
        Pd = Vz * Sdm + wx * Srd - wy * Sddm
        o = np.empty((P, 7, 7, 6))  # rig.added_mass.added_mass_wrench, form by form
        o[..., 0] = -_outer(wy, Pf)
        o[..., 1] = _outer(wx, Pf)
        o[..., 2] = -(A_n * S0 + _embed(wdW[:, 0] * Sr - wdW[:, 1] * Sdm))
        o[..., 3] = -(A_n * Sr + _embed(wdW[:, 0] * Srr - wdW[:, 1] * Srd)) + I_a * _outer(wy, wz)
        o[..., 4] = (A_n * Sdm + _embed(wdW[:, 0] * Srd - wdW[:, 1] * Sddm)) - I_a * _embed(wdW[:, 1])
        o[..., 5] = (_outer(wy, Pr) + _outer(wx, Pd)) - I_a * _outer(wy, wx)
        ob = (o.reshape(P, 98, 3) @ Rt).reshape(P, 7, 7, 6)  # each triple rotated to B
        Qam += ob
        Qam[..., 3:] += _cross_const(r_b, ob[..., :3])  # about O: τ_O = τ_H + r_b × F
    return Qam, Qin


def _cross_const(a, b) -> np.ndarray:
    """``a × b`` for a constant (3,) ``a`` and (…,3) ``b``."""
    out = np.empty(b.shape)
    out[..., 0] = a[1] * b[..., 2] - a[2] * b[..., 1]
    out[..., 1] = a[2] * b[..., 0] - a[0] * b[..., 2]
    out[..., 2] = a[0] * b[..., 1] - a[1] * b[..., 0]
    return out


def _cross_rows(a, b) -> np.ndarray:
    """(P,3,3) ``a[p, i] × b[p]`` for ``a`` (P,3,3) and ``b`` (P,3)."""
    b = b[:, None, :]
    out = np.empty(a.shape)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _compress(Q) -> np.ndarray:
    """(P,28,6) on the products ``z_a z_b`` (a ≤ b, :data:`QUAD_PAIRS`) of quadratic forms
    (P,7,7,6)."""
    out = Q[:, _IU, _JU] + Q[:, _JU, _IU]
    out[:, _IU == _JU] *= 0.5
    return out


def _folded_coefficients(cs):
    """``(|off|, sign) -> (C_L, C_D)`` for the coefficient sets of ``rig.coefficients`` whose
    fits are written out here on the folded angle ``π/2 − |off|`` (``rig.coefficients._fold``:
    ``off = π/2 − |α|``, ``sign`` the lift's), with numpy's
    sine and cosine (on the ~80 strips of a call they cost less than ``kinematics.trig.sin_cos``,
    which pays off on the rig's long arrays; they agree to a few units in the last place); None
    for any other set (its own ``lift_drag`` is called). tests/test_flight_fused.py checks both
    against ``lift_drag`` over all angles."""
    from robowing.rig.coefficients import _CD_FIT, _CD_SHIFT, _CL_FIT, _CL_SHIFT, Dickinson1999, HelmboldBlasius

    if type(cs) is Dickinson1999:
        (l0, l1, kl), (d0, d1, kd) = _CL_FIT, _CD_FIT
        cl0, cd0 = kl * (0.5 * np.pi) - _CL_SHIFT, kd * (0.5 * np.pi) - _CD_SHIFT

        def dickinson(a_off, sign):  # C_L = L0 + L1 sin(k_L α − 7.20°), C_D = D0 − D1 cos(k_D α − 9.82°)
            cl = np.multiply(a_off, -kl)
            cl += cl0
            np.sin(cl, out=cl)
            cl *= l1
            cl += l0
            cl *= sign
            cd = np.multiply(a_off, -kd)
            cd += cd0
            np.cos(cd, out=cd)
            cd *= -d1
            cd += d0
            return cl, cd

        return dickinson
    if type(cs) is HelmboldBlasius:
        a, cf = cs.lift_slope_rad, cs.friction_drag

        def helmbold(a_off, sign):  # C_L = a sin α cos α, C_D = a sin² α + C_f cos² α
            sn, cn = np.cos(a_off), np.sin(a_off)  # of the folded angle π/2 − |off|
            return sign * (a * sn * cn), a * sn * sn + cf * cn * cn

        return helmbold
    return None


def _strip_sums(t: FusedTables, flow: np.ndarray, out: np.ndarray) -> None:
    """The strip sums (the strip features of :class:`FusedTables` ``T``), (K, 3: F_x, F_z, d F_z, 2 sides,
    2: Σ, Σ r), into ``out``, from the strips' flow ``flow`` (K, 4 nf + 2, N): rows
    ``(f·2 + c)·2 + s`` (c: −u_n, u_c) then α̇ per side (``rig.translational``,
    ``rig.rotational``). Every operation is on whole (K, nf, 2, N) arrays."""
    K, N = flow.shape[0], t.r.size
    nf = len(t.flows)
    uv = flow[:, : 4 * nf].reshape(K, nf, 2, 2, N)
    mn, uc = uv[:, :, 0], uv[:, :, 1]  # −u_n, u_c: (K, nf, 2 sides, N)
    speed = mn * mn
    speed += uc * uc
    np.sqrt(speed, out=speed)  # not np.hypot (rig.translational.strip_flow)
    alpha = np.arctan2(mn, uc)  # rig.translational.angle_of_attack: atan2(−u_n, u_c)
    # rig.coefficients._fold and Wing.cop_chord_fraction share |π/2 − |α||.
    off = np.abs(alpha)
    np.subtract(0.5 * np.pi, off, out=off)
    s_off = np.sign(off)
    a_off = np.abs(off, out=off)
    # d_cp = (x̂0 − ξ(α)) c with ξ = ½ + sign(off) (ξ0 − ½ + k π/2 − k |off|) (Wing.cop_chord_fraction)
    d = t.cop_slope_chord * a_off
    np.subtract(t.cop_const_chord, d, out=d)
    d *= s_off
    np.subtract(t.x0_half_chord, d, out=d)
    if t.coefficients is not None:  # on the folded angle π/2 − |off| (rig.coefficients._fold)
        sign = np.copysign(1.0, alpha)
        sign *= s_off
        cl, cd = t.coefficients(a_off, sign)
    else:
        cl, cd = t.cs.lift_drag(alpha)
    k = speed * t.k_tr
    if t.tr_weights is not None:
        k *= t.tr_weights
    cl *= k  # ½ρ U c dr C_L
    cd *= k
    one = nf == 1
    buf = np.empty((K, 3, 2, N)) if one else np.empty((K, 3, nf, 2, N))
    Fx, Fz, dFz = buf[:, 0], buf[:, 1], buf[:, 2]
    if one:
        mn1, uc1, cl1, cd1 = mn[:, 0], uc[:, 0], cl[:, 0], cd[:, 0]
    else:
        mn1, uc1, cl1, cd1 = mn, uc, cl, cd
    # rig.translational: F_x = k (−C_L u_n − C_D u_c), F_z = k (C_L u_c − C_D u_n)
    np.multiply(cl1, mn1, out=Fx)
    Fx -= cd1 * uc1
    np.multiply(cl1, uc1, out=Fz)
    Fz += cd1 * mn1
    if t.rot_flow is not None:  # rig.rotational: C ρ U α̇ c² dr along z_w, C by the edge the flow meets first
        f = t.rot_flow
        Fr = np.where(uc[:, f] >= 0.0, t.rot_le, t.rot_te)
        Fr *= speed[:, f]
        Fr *= flow[:, 4 * nf :]
        if one:
            Fz += Fr
        else:
            Fz[:, f] += Fr
    np.multiply(Fz, d[:, 0] if one else d, out=dFz)
    if one:
        np.matmul(buf.reshape(K, 6, N), t.r_sums, out=out.reshape(K, 6, 2))
    else:
        np.matmul(buf.sum(axis=2).reshape(K, 6, N), t.r_sums, out=out.reshape(K, 6, 2))


def _scalar_tables(t: FusedTables) -> tuple:
    """``(L_strips, T_full)`` for a phase index shared by the batch, built on first use (a model
    whose rows are a stack of flights, ``ensemble.stacked_model``, never needs them):
    ``L_strips`` (P, 7, (4 nf + 2) N) the strips' flow straight from z; ``T_full`` ``T`` with,
    for the rhs, the quaternion rate's 12 rows ``q_a ω_b`` and 4 columns in front."""
    got = t.lazy.get("scalar")
    if got is not None:
        return got
    P = t.T.shape[0]
    L_strips = None
    if t.L is not None:
        nf4 = 4 * len(t.flows)
        N = t.r.size
        L_strips = np.concatenate([(t.L[:, :, : 2 * nf4].reshape(P, 7, nf4, 2) @ t.r12).reshape(P, 7, nf4 * N), np.repeat(t.L[:, :, 2 * nf4 :], N, axis=2)], axis=2)
    T = t.T
    if t.kind == "rhs":  # rows as _shared_phase_rhs's features; columns q̇ (4), [V̇, ω̇] (6)
        n = T.shape[1]
        T = np.zeros((P, n + 22, 10))
        T[:, :28, 4:] = t.T[:, :28]
        T[:, 28:40, :4] = _TQD  # (the 10 rows after them, q_a q_b, are not loads: zero)
        T[:, 50:, 4:] = t.T[:, 28:]
    t.lazy["scalar"] = (L_strips, T)
    return t.lazy["scalar"]


# The 28 products z_a z_b (a ≤ b, QUAD_PAIRS' order) are 1, z_1..z_6 and the 21 products of
# (V, ω) with a ≤ b: taken from the state's columns 7–12.
_I6, _J6 = np.triu_indices(6)
_XI, _XJ = 7 + _I6, 7 + _J6
# |q|² and the products q_a q_b (a ≤ b) of R_BE (``_TQ`` folded onto them): columns 0–8 R_BE − I
# (row-major) times |q|², column 9 |q|².
_I4, _J4 = np.triu_indices(4)
_TQ10 = np.zeros((10, 10))
for _k, (_a, _b) in enumerate(zip(_I4, _J4)):
    _TQ10[_k, :9] = _TQ[4 * _a + _b] + (_TQ[4 * _b + _a] if _a != _b else 0.0)
    _TQ10[_k, 9] = 1.0 if _a == _b else 0.0
_QI, _QJ = 3 + _I4, 3 + _J4
# q̇'s 12 products q_a ω_b (``_TQD``'s rows)
_QWI, _QWJ = 3 + np.repeat(np.arange(4), 3), 10 + np.tile(np.arange(3), 4)
# All the state's products a call needs, in one pass: (V, ω) pairs, q_a ω_b, q_a q_b.
_PI, _PJ = np.concatenate([_XI, _QWI, _QI]), np.concatenate([_XJ, _QWJ, _QJ])


def _features(t: FusedTables, X, j, scalar: bool, extra: int = 0) -> np.ndarray:
    """(K, n): the 28 products ``z_a z_b`` of ``z = [1, V, ω]`` from the states ``X`` (K,13)
    (only columns 7–12 read), the strip sums, then room for gravity's three and ``extra`` more."""
    K = X.shape[0]
    F = np.empty((K, t.T.shape[1] + extra))
    F[:, 0] = 1.0
    F[:, 1:7] = X[:, 7:13]
    np.multiply(X.take(_XI, axis=1), X.take(_XJ, axis=1), out=F[:, 7:28])
    if t.L is not None:
        z = F[:, :7]
        if scalar:
            flow = (z @ _scalar_tables(t)[0][j]).reshape(K, -1, t.r.size)
        else:
            lin = np.einsum("ka,kam->km", z, t.L[j])
            nf4 = 4 * len(t.flows)
            flow = np.empty((K, nf4 + 2, t.r.size))
            np.matmul(lin[:, : 2 * nf4].reshape(K, nf4, 2), t.r12, out=flow[:, :nf4])
            flow[:, nf4:] = lin[:, 2 * nf4 :, None]
        _strip_sums(t, flow, F[:, 28:40].reshape(K, 3, 2, 2))
    return F


def fused_aero_wrench(model, j, V_body, omega_body) -> np.ndarray:
    """(K,6) ``FlightModel.aero_wrench_reference`` (both wings, about O in B, zero body
    acceleration) from the fused tables."""
    t = fused_tables(model, "aero")
    V = np.atleast_2d(np.asarray(V_body, dtype=float))
    w = np.atleast_2d(np.asarray(omega_body, dtype=float))
    K = max(V.shape[0], w.shape[0], np.size(j))
    V, w = np.broadcast_to(V, (K, 3)), np.broadcast_to(w, (K, 3))
    X = np.zeros((K, 13))
    X[:, 7:10], X[:, 10:13] = V, w
    scalar = np.ndim(j) == 0
    if K > CHUNK:
        jj = j if scalar else np.broadcast_to(j, (K,))
        return np.concatenate([fused_aero_wrench(model, jj if scalar else jj[a : a + CHUNK], V[a : a + CHUNK], w[a : a + CHUNK]) for a in range(0, K, CHUNK)])
    F = _features(t, X, j, scalar)
    return F @ t.T[j] if scalar else np.einsum("ka,kab->kb", F, t.T[j])


#: States per pass: a larger batch goes in blocks of this many, so that each pass's (K, 2, N)
#: temporaries stay small (~40 kB: in cache and below the allocator's mmap threshold); measured
#: in benchmarks/bench_flight.py's ensemble, where one pass over 256 states was slower than the
#: component-wise path.
CHUNK = 32


def fused_rhs(model, j, X) -> np.ndarray:
    """(K,13) ``FlightModel.rhs_reference`` from the fused tables."""
    t = fused_tables(model, "rhs")
    if X.ndim != 2:
        X = np.atleast_2d(X)
    K = X.shape[0]
    scalar = isinstance(j, (int, np.integer))
    if K > CHUNK:
        out = np.empty((K, 13))
        jj = j if scalar else np.broadcast_to(j, (K,))
        for a in range(0, K, CHUNK):
            out[a : a + CHUNK] = fused_rhs(model, jj if scalar else jj[a : a + CHUNK], X[a : a + CHUNK])
        return out
    if scalar:
        return _shared_phase_rhs(t, j, X)
    out = np.empty((K, 13))
    F = _features(t, X, j, scalar)
    # R_BE of the (not yet renormalised) quaternion, kinematics.frames.quat_to_matrix's
    o = X.take(_QI, axis=1)
    o *= X.take(_QJ, axis=1)
    o = o @ _TQ10
    R = o[:, :9]
    R /= o[:, 9:10]  # R_BE − I
    if t.gravity:  # its third row (less e_z, which is in the tables' constant term)
        g0 = 40 if t.L is not None else 28
        F[:, g0 : g0 + 3] = R[:, 6:9]
    pos = np.matmul(R.reshape(K, 3, 3), X[:, 7:10, None])[:, :, 0]
    np.add(pos, X[:, 7:10], out=out[:, :3])
    out[:, 7:] = np.einsum("ka,kab->kb", F, t.T[j])
    np.matmul(X.take(_QWI, axis=1) * X.take(_QWJ, axis=1), _TQD, out=out[:, 3:7])
    return out


def _shared_phase_rhs(t: FusedTables, j: int, X) -> np.ndarray:
    """:func:`fused_rhs` for a phase shared by the batch (every RK4 stage): the features are
    ``[1, V, ω]``, their 21 products, ``q_a ω_b`` (12, q̇'s), ``q_a q_b`` (10, R_BE's), the
    strip sums and R_BE's third row, all products in one pass, and ``[q̇, V̇, ω̇]`` is one
    matrix product with the shared-phase table."""
    K = X.shape[0]
    L_strips, T = _scalar_tables(t)
    F = np.empty((K, T.shape[1]))
    F[:, 0] = 1.0
    F[:, 1:7] = X[:, 7:13]
    np.multiply(X.take(_PI, axis=1), X.take(_PJ, axis=1), out=F[:, 7:50])
    if L_strips is not None:
        flow = (F[:, :7] @ L_strips[j]).reshape(K, -1, t.r.size)
        _strip_sums(t, flow, F[:, 50:62].reshape(K, 3, 2, 2))
    # R_BE of the (not yet renormalised) quaternion, kinematics.frames.quat_to_matrix's
    o = F[:, 40:50] @ _TQ10
    R = o[:, :9]
    R /= o[:, 9:10]  # R_BE − I
    if t.gravity:  # its third row (less e_z, which is in the tables' constant term)
        F[:, -3:] = R[:, 6:9]
    out = np.empty((K, 13))
    np.matmul(F, T[j], out=out[:, 3:])
    pos = np.matmul(R.reshape(K, 3, 3), X[:, 7:10, None])[:, :, 0]
    np.add(pos, X[:, 7:10], out=out[:, :3])
    return out
