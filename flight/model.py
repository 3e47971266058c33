"""The insect in free flight: the rig's blade-element force model on a rigid body with massive wings.

Frames (docs/frames.md, docs/flight.md): earth frame E (x forward, y right, **z down**, gravity
+g z_E); body frame B, parallel to the stroke-plane frame S, origin O at the insect's centre of
mass for its reference kinematics (the species' own, wingbeat-averaged), the wing base (hinge) H
at ``r_b = (0, 0, −l_b)`` in B. Aircraft axes: u, v, w and p, q, r are the velocity of O and the
angular velocity, in B.

State (13 per row, ``STATE13``): position of O in E, the attitude quaternion ``(q_w, q_x, q_y,
q_z)`` of B in E (``R_body_to_earth``), ``[u, v, w]`` and ``[p, q, r]``. No small-angle
assumption anywhere.

Wings. Each wing plays its own waveforms relative to the body (``controls.FlightControls``
through ``kinematics.trajectory.wing_frames``), so the wing flow takes in the body's motion
exactly as the rig takes in the stroke plane's: the hinge moves at ``V + ω × r_b``, accelerates
at ``V̇ + ω × V + ω̇ × r_b + ω × (ω × r_b)``, the wing turns at ``ω + ω_W/B`` with lab derivative
``ω̇ + ω̇_W/B + ω × ω_W/B`` — the ``BladeMotion`` the rig builds from a trajectory, here built from
the state. The aerodynamic components are the rig's own functions (``rig.translational``,
``rig.rotational``, ``rig.added_mass``). The wake model is left out (docs/flight.md, "Wake").
The aerodynamic model (``aero_model``, ``data/models/aero.toml``) sets the coefficient set (bound
to the species' R²/S and its Re at the species' own kinematics) and whether the hover induced
flow (``rig.induced_flow``) is on: a uniform downwash along the stroke-plane normal +z_S, frozen in the body frame, its
magnitude the momentum balance of the wings' mean translational force with the body held still
at the model's controls (recomputed by ``with_controls``, so a trimmed hover carries its
weight's downwash), unchanged by the body's motion — in the flight, the monodromy, the averaged
Jacobian and the aerodynamic derivatives alike (docs/aerodynamics.md).

Rigid-body equations about O (O fixed in B), for the body part (mass m_b, first moment s_b,
inertia J_b about O) and the wings' mass points ``m_k`` at ``ρ_k(t)`` (prescribed in B)::

    M V̇ − [S]× ω̇ = F − M ω × V − ω × (ω × S) − 2 ω × Ṡ − S̈
    [S]× V̇ + J ω̇ = τ − S × (ω × V) − ω × J ω − 2 C ω − H

with ``S = s_b + Σ m_k ρ_k``, ``J = J_b + Σ m_k (|ρ_k|² 1 − ρ_k ρ_kᵀ)``, ``Ṡ, S̈`` the relative
derivatives, ``C = Σ m_k ((ρ_k·ρ̇_k) 1 − ρ̇_k ρ_kᵀ)`` and ``H = Σ m_k ρ_k × ρ̈_k``; F, τ the
aerodynamic and gravity loads about O. The added-mass load is affine in the body's acceleration
``[V̇, ω̇]``; its acceleration part ``G(t) [V̇, ω̇]`` is moved to the left, so the mass matrix is
``M(t) − G(t)`` (the wings' inertia and the fluid's added mass, none of it lagged). Everything
that depends on the wing phase only (frames, ρ_k and derivatives, S, J, C, H, ``(M − G)⁻¹``) is
tabulated at the integrator's stage times once per set of controls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from robowing.kinematics.config import InputError, require_choice, require_range
from robowing.kinematics.frames import LEVI_CIVITA as _EPS, euler_to_quat, quat_to_euler, quat_to_matrix
from robowing.kinematics.trajectory import SIDES, wing_frames
from robowing.flight.controls import FlightControls
from robowing.flight.fused import fused_aero_wrench, fused_rhs
from robowing.rig import reynolds
from robowing.rig.added_mass import added_mass_wrench
from robowing.rig.blade import BladeMotion
from robowing.rig.body_loads import mass_points_wing
from robowing.rig.coefficients import coefficient_set
from robowing.rig.induced_flow import disc_area_per_wing, induced_flow_wrench, self_consistent_velocity
from robowing.rig.rotational import rotational_wrench, theoretical_rotational_coefficient
from robowing.rig.species import Species
from robowing.rig.translational import strip_flow, translational_wrench
from robowing.rig.wake import wake_wrench
from robowing.rig.wing import Wing

__all__ = [
    "cross",
    "STATE13",
    "STATE8",
    "FLIGHT_COMPONENTS",
    "FLIGHT_COMPONENTS_ALL",
    "InsectBody",
    "insect_body",
    "FlightModel",
    "skew",
    "rigid_wing_mass_sums",
]

STATE13 = ("x", "y", "z", "q_w", "q_x", "q_y", "q_z", "u", "v", "w", "p", "q", "r")
#: The states of the stroboscopic map: position and heading are neutral and left out.
STATE8 = ("u", "v", "w", "p", "q", "r", "phi", "theta")
#: Aerodynamic components of free flight (the rig's, without the wake: docs/flight.md).
FLIGHT_COMPONENTS = ("translational", "rotational", "added_mass")
#: What free flight may play: those and the hover induced flow (an aerodynamic model turns it on).
FLIGHT_COMPONENTS_ALL = FLIGHT_COMPONENTS + ("induced_flow",)


def cross(a, b) -> np.ndarray:
    """``a × b`` over the last axis (broadcast); ``np.cross`` costs ~50 µs a call in the hot path."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def skew(v) -> np.ndarray:
    """(…,3,3) cross-product matrix ``[v]×`` with ``[v]× w = v × w``."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


@dataclass(frozen=True)
class InsectBody:
    """The insect's rigid body without its wings, and where its wings are hinged.

    ``mass_kg`` m_b (total minus both wings), ``first_moment_kg_m`` s_b about O in B,
    ``inertia_O_kg_m2`` J_b about O in B (3,3), ``hinge_body_m`` r_b = (0, 0, −l_b),
    ``wing`` the (massive) wing, ``total_mass_kg`` m.
    """

    mass_kg: float
    first_moment_kg_m: np.ndarray
    inertia_O_kg_m2: np.ndarray
    hinge_body_m: np.ndarray
    wing: Wing
    total_mass_kg: float


def _wing_points(wing: Wing, n_strips: int):
    strips = wing.strips(n_strips)
    m, pos = mass_points_wing(wing, strips)
    return strips, m, pos


def _played_waveforms(c, kinematics):
    """(stroke, rotation, deviation) one wing plays under its controls ``c``: the sinusoids of
    ``c``, or with a measured set (``Species.kinematics``) the set's shapes at the controls'
    amplitudes, the controls' mean stroke and rotation offsets and timing added to the set's."""
    stroke, rotation = c.stroke(), c.rotation()
    if kinematics is None:
        return stroke, rotation, None
    ks, kr = kinematics.stroke, kinematics.rotation
    return (
        replace(ks, amplitude_rad=stroke.amplitude_rad, offset_rad=ks.offset_rad + stroke.offset_rad),
        replace(kr, amplitude_rad=rotation.amplitude_rad, offset_rad=kr.offset_rad + rotation.offset_rad,
                phase_rad=math.remainder(kr.phase_rad + rotation.phase_rad, 2.0 * math.pi)),
        kinematics.deviation,
    )  # fmt: skip


def _phase_tables(controls: FlightControls, freq_hz: float, t_hat: np.ndarray, kinematics=None, stroke_plane_rad: float = 0.0) -> dict:
    """Per side: ``R`` (P,3,3) R_wing_to_body, ``w`` (P,3) ω_W/B and ``wd`` (P,3) its derivative in B.

    ``kinematics``: a measured set (``_played_waveforms``), with its deviation; ``stroke_plane_rad``:
    S inclined to B about y_b, nose-up positive (``Species.stroke_plane_angle_rad``)."""
    out = {}
    n = freq_hz
    for side in SIDES:
        stroke, rotation, deviation = _played_waveforms(controls.side(side), kinematics)
        phi, phi_d, phi_dd = stroke.evaluate(t_hat)
        psi, psi_d, psi_dd = rotation.evaluate(t_hat)
        dev = None
        if deviation is not None:
            th, th_d, th_dd = deviation.evaluate(t_hat)
            dev = (th, th_d * n, th_dd * n * n)
        wf = wing_frames(side, phi, psi, phi_d * n, psi_d * n, phi_dd * n * n, psi_dd * n * n, deviation=dev)
        R, w, wd = wf.R_wing_to_stroke, wf.omega_wing_stroke_rad_s, wf.omega_dot_wing_stroke_rad_s2
        if stroke_plane_rad != 0.0:  # R_SB = R_y(χ): vectors of S into B
            c, s = math.cos(stroke_plane_rad), math.sin(stroke_plane_rad)
            Q = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
            R, w, wd = np.einsum("ij,pjk->pik", Q, R), w @ Q.T, wd @ Q.T
        out[side] = {"R": R, "w": w, "wd": wd, "phi": phi, "psi": psi}
    return out


def _wing_mass_sums(tables: dict, r_b: np.ndarray, m: np.ndarray, pos_wing: np.ndarray) -> dict:
    """Σ over both wings' mass points of the prescribed-motion terms, each (P, …) in B."""
    P = tables["right"]["R"].shape[0]
    S = np.zeros((P, 3))
    Sd = np.zeros((P, 3))
    Sdd = np.zeros((P, 3))
    J = np.zeros((P, 3, 3))
    C = np.zeros((P, 3, 3))
    H = np.zeros((P, 3))
    h_rel = np.zeros((P, 3))
    eye = np.eye(3)
    for side in SIDES:
        tb = tables[side]
        rel = np.einsum("pij,kj->pki", tb["R"], pos_wing)  # (P,K,3) point from the hinge
        w = tb["w"][:, None, :]
        wd = tb["wd"][:, None, :]
        rho = r_b + rel
        rho_d = np.cross(w, rel)
        rho_dd = np.cross(wd, rel) + np.cross(w, rho_d)
        S += np.einsum("k,pki->pi", m, rho)
        Sd += np.einsum("k,pki->pi", m, rho_d)
        Sdd += np.einsum("k,pki->pi", m, rho_dd)
        rr = np.einsum("pki,pki->pk", rho, rho)
        J += np.einsum("k,pk->p", m, rr)[:, None, None] * eye - np.einsum("k,pki,pkj->pij", m, rho, rho)
        rrd = np.einsum("pki,pki->pk", rho, rho_d)
        C += np.einsum("k,pk->p", m, rrd)[:, None, None] * eye - np.einsum("k,pki,pkj->pij", m, rho_d, rho)
        H += np.einsum("k,pki->pi", m, np.cross(rho, rho_dd))
        h_rel += np.einsum("k,pki->pi", m, np.cross(rho, rho_d))
    return {"S": S, "Sd": Sd, "Sdd": Sdd, "J": J, "C": C, "H": H, "h_rel": h_rel}


def rigid_wing_mass_sums(tables: dict, r_b: np.ndarray, m: np.ndarray, pos_wing: np.ndarray) -> dict:
    """:func:`_wing_mass_sums` from the wing's mass moments instead of its points: a rigid
    wing's points sit at ``ρ_k = r_b + R p_k``, so every sum over them needs only the wing's
    mass M₀ = Σ m_k, first moment s = Σ m_k p_k and second moment I = Σ m_k p_k p_kᵀ (wing frame,
    about the hinge), rotated: with q = R s and Q = R I Rᵀ, ``S = M₀ r_b + q``, ``Ṡ = ω × q``,
    ``S̈ = ω̇ × q + ω × (ω × q)``, ``Σ m ρρᵀ = M₀ r_b r_bᵀ + r_b qᵀ + q r_bᵀ + Q``,
    ``Σ m ρ̇ρᵀ = [ω]× (q r_bᵀ + Q)``, and ``Σ m ρ × (A ρ_rel) = r_b × A q + ε : (A Qᵀ)`` for the
    ``H`` (A = [ω̇]× + [ω]×²) and ``h_rel`` (A = [ω]×) terms. The same dict, (P, …) in B; a
    batch of flights costs O(P) small products rather than O(P × points) (tested against the
    point sums). What the model's tables use (the point sums stay as the check)."""
    M0 = float(m.sum())
    s_w = m @ pos_wing
    I_w = np.einsum("k,ki,kj->ij", m, pos_wing, pos_wing)
    P = tables["right"]["R"].shape[0]
    out = {k: np.zeros((P, 3)) for k in ("S", "Sd", "Sdd", "H", "h_rel")} | {k: np.zeros((P, 3, 3)) for k in ("J", "C")}
    eye = np.eye(3)
    rb = np.broadcast_to(r_b, (P, 3))
    for side in SIDES:
        tb = tables[side]
        R, w, wd = tb["R"], tb["w"], tb["wd"]
        q = R @ s_w
        Q = R @ I_w @ np.swapaxes(R, 1, 2)
        wq = cross(w, q)
        out["S"] += M0 * rb + q
        out["Sd"] += wq
        out["Sdd"] += cross(wd, q) + cross(w, wq)
        qr = q[:, :, None] * r_b[None, None, :]  # q r_bᵀ
        rr = M0 * np.outer(r_b, r_b) + np.swapaxes(qr, 1, 2) + qr + Q
        out["J"] += np.trace(rr, axis1=1, axis2=2)[:, None, None] * eye - rr
        Wx = skew(w)
        dr = Wx @ (qr + Q)
        out["C"] += np.trace(dr, axis1=1, axis2=2)[:, None, None] * eye - dr
        A = skew(wd) + Wx @ Wx
        out["H"] += cross(rb, np.einsum("pij,pj->pi", A, q)) + np.einsum("ijk,pkl,pjl->pi", _EPS, A, Q)
        out["h_rel"] += cross(rb, wq) + np.einsum("ijk,pkl,pjl->pi", _EPS, Wx, Q)
    return out


def insect_body(species: Species, n_strips: int = 40, n_phase: int = 256) -> InsectBody:
    """The body of ``species`` with O at the centre of mass of the whole insect averaged over a
    wingbeat of the species' own kinematics (``FlightControls.from_species``).

    Needs ``wing_mass_kg`` in the species file. The body part's inertia about its own centre
    of mass is the species' (``Species.inertia_body_kg_m2``: measured, or the ellipsoid estimate).
    """
    if species.wing_mass_kg is None:
        raise InputError(f"species {species.name}: wing_mass_kg is missing (free flight needs the wings' mass, with its source)")
    wing = species.wing()
    r_b = np.array([0.0, 0.0, -species.l_b_m])
    _, m, pos = _wing_points(wing, n_strips)
    t_hat = np.arange(n_phase) / n_phase
    tables = _phase_tables(FlightControls.from_species(species), species.wingbeat_frequency_hz, t_hat, species.kinematics, species.stroke_plane_angle_rad)
    S_w_mean = _wing_mass_sums(tables, r_b, m, pos)["S"].mean(axis=0)
    m_b = species.body_mass_kg - 2.0 * float(m.sum())
    c_b = -S_w_mean / m_b  # so that the whole insect's mean first moment about O is zero
    I = species.inertia_body_kg_m2
    J_cg = np.array([[I["I_xx"], 0.0, -I["I_xz"]], [0.0, I["I_yy"], 0.0], [-I["I_xz"], 0.0, I["I_zz"]]])
    J_O = J_cg + m_b * (c_b @ c_b * np.eye(3) - np.outer(c_b, c_b))
    return InsectBody(m_b, m_b * c_b, J_O, r_b, wing, species.body_mass_kg)


class FlightModel:
    """Free flight of ``species`` under fixed ``controls``, tabulated for a fixed-step integrator.

    ``steps_per_wingbeat`` N fixed steps per wingbeat, the first starting at a stroke reversal
    (t̂ = 0); the tables hold the 2N phases ``t̂_j = j/(2N)`` that RK4's stages visit (step k uses
    j = 2k, 2k+1, 2k+2). ``components``: aerodynamic components (default
    :data:`FLIGHT_COMPONENTS`; ``()`` for a vacuum); ``gravity`` on or off.
    """

    def __init__(
        self,
        species: Species,
        controls: FlightControls | None = None,
        components=FLIGHT_COMPONENTS,
        gravity: bool = True,
        steps_per_wingbeat: int = 64,
        n_strips: int = 40,
        coefficients: str = "dickinson1999",
        body: InsectBody | None = None,
        reference_speed: float | None = None,
        wake_flow: dict | None = None,
        aero_model: str | None = None,
        induced_velocity_m_s: float | None = None,
    ):
        if aero_model is not None:
            from robowing.rig.model import load_aero_model

            am = load_aero_model(aero_model)
            coefficients = am.coefficients
            components = tuple(c for c in components if c != "induced_flow") + (("induced_flow",) if am.induced_flow else ())
            self.induced_power_factor = am.induced_power_factor
        else:
            self.induced_power_factor = 1.2
        #: The aerodynamic model's name (None: the ``coefficients`` and ``components`` given).
        self.aero_model = aero_model
        for c in components:
            require_choice("flight components", c, FLIGHT_COMPONENTS_ALL)
        require_range("steps_per_wingbeat", steps_per_wingbeat, 8, 100000)
        self.species = species
        self.controls = controls or FlightControls.from_species(species)
        self.components = tuple(components)
        self.gravity = bool(gravity)
        self.steps_per_wingbeat = int(steps_per_wingbeat)
        self.n_strips = int(n_strips)
        self.coefficients = coefficients
        self.body = body or insect_body(species, n_strips)
        #: Frozen wake (docs/flight.md, "Wake"): side -> (A (2N,3), B (2N,3)), the wake flow
        #: ``A + r B`` at strip radius r in the wing frame at each phase; None: no wake.
        self.wake_flow = wake_flow
        if wake_flow is not None:
            for side in SIDES:
                A, B = wake_flow[side]
                if np.shape(A) != (2 * int(steps_per_wingbeat), 3) or np.shape(B) != (2 * int(steps_per_wingbeat), 3):
                    raise InputError(f"wake_flow[{side}]: need (A, B) of shape ({2 * int(steps_per_wingbeat)}, 3) each, one row per tabulated phase")
        self.freq_hz = species.wingbeat_frequency_hz
        self.period_s = 1.0 / self.freq_hz
        self.g_m_s2 = species.g_m_s2 if gravity else 0.0
        self.rho = species.air_density_kg_m3
        #: U = 2ΦnR r̂2 of the species (Table 1's velocity scale, ``rig.reynolds.reference_speed``).
        self.reference_speed_m_s = (
            reference_speed if reference_speed is not None else reynolds.reference_speed(species.wing(), species.wingbeat_frequency_hz, species.stroke_amplitude_rad)
        )
        wing = self.body.wing
        self.wing = wing
        self.strips, m_pts, pos_pts = _wing_points(wing, n_strips)
        #: The rotation axis's chord fraction, one float or (N,) strip by strip along an outline.
        self.x0_hat = wing.axis_fractions(self.strips.r_m)
        sp_U = reynolds.reference_speed(species.wing(), species.wingbeat_frequency_hz, species.stroke_amplitude_rad)
        #: Re of the species' own kinematics (``rig.reynolds``), for a Reynolds-dependent set.
        self.reynolds_number = sp_U * wing.mean_chord_m / species.air().kinematic_viscosity_m2_s
        self.cs = coefficient_set(coefficients, 0.5 * wing.aspect_ratio, self.reynolds_number)
        self.c_rot = theoretical_rotational_coefficient(self.x0_hat)
        self.n_phase = 2 * self.steps_per_wingbeat
        self.t_hat = np.arange(self.n_phase) / self.n_phase
        self.tables = _phase_tables(self.controls, self.freq_hz, self.t_hat, species.kinematics, species.stroke_plane_angle_rad)
        sums = rigid_wing_mass_sums(self.tables, self.body.hinge_body_m, m_pts, pos_pts)
        self.mass_kg = self.body.mass_kg + 2.0 * float(m_pts.sum())
        self.S = self.body.first_moment_kg_m + sums["S"]
        self.Sd, self.Sdd, self.C, self.H, self.h_rel = sums["Sd"], sums["Sdd"], sums["C"], sums["H"], sums["h_rel"]
        self.J = self.body.inertia_O_kg_m2 + sums["J"]
        M6 = np.zeros((self.n_phase, 6, 6))
        M6[:, :3, :3] = self.mass_kg * np.eye(3)
        M6[:, :3, 3:] = -skew(self.S)
        M6[:, 3:, :3] = skew(self.S)
        M6[:, 3:, 3:] = self.J
        self.mass_matrix = M6
        self.added_mass_matrix = self._added_mass_matrix() if "added_mass" in self.components else np.zeros_like(M6)
        self.mass_matrix_inv = np.linalg.inv(M6 - self.added_mass_matrix)
        # Stacked per-side constants for the batched aerodynamics (rows: right block, left block).
        self._R = np.stack([self.tables[s]["R"] for s in SIDES])  # (2,P,3,3)
        self._w = np.stack([self.tables[s]["w"] for s in SIDES])
        self._wd = np.stack([self.tables[s]["wd"] for s in SIDES])
        #: The frozen induced velocity [m/s] along the stroke-plane normal +z_S (0 without
        #: ``induced_flow``); ``_stroke_normal_B`` that normal in B (S inclined by χ about y_b).
        chi = float(getattr(species, "stroke_plane_angle_rad", 0.0))
        self._stroke_normal_B = np.array([math.sin(chi), 0.0, math.cos(chi)])
        self.induced_velocity_m_s = 0.0
        if "induced_flow" in self.components:
            self.induced_velocity_m_s = self._still_body_induced_velocity() if induced_velocity_m_s is None else float(induced_velocity_m_s)

    def __getstate__(self) -> dict:
        # The fused tables (flight.fused) are a cache, rebuilt on first use: not sent to a worker.
        state = self.__dict__.copy()
        state.pop("_fused_cache", None)
        return state

    # -- construction helpers -----------------------------------------------------------------
    def with_controls(self, controls: FlightControls) -> "FlightModel":
        """The same insect and settings under other controls (the body is kept)."""
        return FlightModel(self.species, controls, self.components, self.gravity, self.steps_per_wingbeat, self.n_strips, self.coefficients, self.body, self.reference_speed_m_s, self.wake_flow, self.aero_model)

    def with_wake(self, wake_flow: dict | None) -> "FlightModel":
        """The same model with a frozen wake flow (or none)."""
        return FlightModel(self.species, self.controls, self.components, self.gravity, self.steps_per_wingbeat, self.n_strips, self.coefficients, self.body, self.reference_speed_m_s, wake_flow, self.aero_model, self.induced_velocity_m_s if "induced_flow" in self.components else None)

    def _still_body_induced_velocity(self) -> float:
        """The momentum balance (``rig.induced_flow.self_consistent_velocity``) of one wing's
        mean translational force along −z_S (the stroke-plane normal), the body held still at
        these controls."""
        j = np.arange(self.n_phase)
        zero = np.zeros((self.n_phase, 3))
        saved = self.components
        self.components = ("translational", "induced_flow")

        def thrust(v):  # one wing's mean force along −z_S
            self.induced_velocity_m_s = v
            return float(-(self.aero_wrench(j, zero, zero)[:, :3] @ self._stroke_normal_B).mean()) / 2.0

        try:
            phi = 0.5 * (self.controls.right.stroke_amplitude_rad + self.controls.left.stroke_amplitude_rad)
            return self_consistent_velocity(thrust, self.rho, disc_area_per_wing(self.wing.length_m, phi), self.induced_power_factor)
        finally:
            self.components = saved

    def _added_mass_matrix(self) -> np.ndarray:
        """(P,6,6) G(t): the added-mass wrench about O in B per unit body acceleration [V̇, ω̇].

        ``rig.added_mass`` is affine in the hinge's acceleration and the wing's angular
        acceleration; played with zero velocity and unit accelerations it gives its linear part
        ``M_am`` (6×6, wing frame, constant for a rigid wing).
        """
        z = np.zeros((6, 3))
        eye = np.eye(6)
        bm = BladeMotion(z, eye[:, :3], z, eye[:, 3:], self.strips.r_m, self.strips.chord_m, self.strips.width_m, self.x0_hat)
        M_am = self.rho * added_mass_wrench(bm, 1.0).T  # (6 wrench, 6 accel) in W
        r_b = self.body.hinge_body_m
        Jac = np.eye(6)
        Jac[:3, 3:] = -skew(r_b)  # a_H = V̇ − r_b × ω̇ (+ state terms)
        G = np.zeros((self.n_phase, 6, 6))
        for side in SIDES:
            R = self.tables[side]["R"]
            Rot = np.zeros((self.n_phase, 6, 6))
            Rot[:, :3, :3] = R
            Rot[:, 3:, 3:] = R
            G += Jac.T @ Rot @ M_am @ np.swapaxes(Rot, 1, 2) @ Jac
        return G

    # -- loads ------------------------------------------------------------------------------------
    def aero_wrench(self, j, V_body, omega_body, per_component: bool = False):
        """Aerodynamic wrench (K,6) [N, N·m] about O in B at phase index ``j`` (int or (K,)),
        for body velocities ``V_body``, ``omega_body`` (K,3), **zero body acceleration** (the
        acceleration part of the added mass is in the mass matrix). Both wings.

        Evaluated by the fused path (``flight.fused``), equal to :meth:`aero_wrench_reference`
        to rounding. With ``per_component``: a dict component -> (K,6) as well (the reference
        path, which keeps the components apart); so too a model whose tables stack many flights'
        controls (:meth:`uses_fused`).
        """
        if per_component or not self.uses_fused():
            return self.aero_wrench_reference(j, V_body, omega_body, per_component=per_component)
        return fused_aero_wrench(self, j, V_body, omega_body)

    def uses_fused(self) -> bool:
        """Whether :meth:`rhs` and :meth:`aero_wrench` take the fused path: yes, unless the
        phase tables hold more than one wingbeat's rows (``ensemble.stacked_model``: a row block
        per flight's controls), where the fused tables, built per row, would cost more time and
        memory than they save over the few wingbeats each stack is flown."""
        return self._R.shape[1] == self.n_phase

    def aero_wrench_reference(self, j, V_body, omega_body, per_component: bool = False):
        """:meth:`aero_wrench` component by component: each wing's ``BladeMotion`` built from the
        state and the rig's force functions called one by one (the formulation the fused path is
        checked against)."""
        V = np.atleast_2d(V_body)
        w = np.atleast_2d(omega_body)
        K = V.shape[0]
        l_b = -self.body.hinge_body_m[2]
        # r_b = (0, 0, −l_b): ω × r_b = l_b (−ω_y, ω_x, 0).
        w_x_rb = np.zeros_like(w)
        w_x_rb[:, 0], w_x_rb[:, 1] = -l_b * w[:, 1], l_b * w[:, 0]
        v_H = V + w_x_rb
        a_H = cross(w, V + w_x_rb)  # ω × V + ω × (ω × r_b)
        scalar = np.ndim(j) == 0
        R = self._R[:, j][:, None] if scalar else self._R[:, j]  # (2,1|K,3,3): R_wing_to_body
        wr = self._w[:, j][:, None] if scalar else self._w[:, j]  # (2,1|K,3)
        wdr = self._wd[:, j][:, None] if scalar else self._wd[:, j]
        omega = w + wr
        omega_dot = wdr + cross(np.broadcast_to(w, omega.shape), wr)

        def to_wing(x):  # (…,K,3) in B -> (2K,3) in W: x_W = R^T x
            return np.matmul(np.broadcast_to(x, (2, K, 3))[..., None, :], R)[..., 0, :].reshape(2 * K, 3)

        bm = BladeMotion(to_wing(v_H), to_wing(a_H), to_wing(omega), to_wing(omega_dot), self.strips.r_m, self.strips.chord_m, self.strips.width_m, self.x0_hat)
        flow = strip_flow(bm, *bm.axis_flow(), self.wing.cop_chord_fraction)
        parts = {}
        induced = "induced_flow" in self.components
        if "translational" in self.components or self.wake_flow is not None or induced:
            w_tr = translational_wrench(bm, flow, self.rho, self.cs)
            if "translational" in self.components:
                parts["translational"] = w_tr
            wake_flow_in, w_base = flow, w_tr
            if induced:
                # The frozen downwash along the stroke-plane normal z_S (in B: R_y(χ) e_z), in
                # each wing's frame.
                A_in = to_wing(self.induced_velocity_m_s * self._stroke_normal_B)
                parts["induced_flow"], wake_flow_in = induced_flow_wrench(bm, flow, A_in, self.rho, self.cs, self.wing.cop_chord_fraction, w_tr)
                w_base = w_tr + parts["induced_flow"]
            if self.wake_flow is not None:
                AB = [np.stack([self.wake_flow[s][k][j] for s in SIDES]) for k in (0, 1)]  # (2,[K],3)
                A, B = (np.broadcast_to(x[:, None] if scalar else x, (2, K, 3)).reshape(2 * K, 3) for x in AB)
                parts["wake"] = wake_wrench(bm, wake_flow_in, (A, B), self.rho, self.cs, self.wing.cop_chord_fraction, w_base)
        if "rotational" in self.components:
            parts["rotational"] = rotational_wrench(bm, flow, self.rho, self.c_rot)
        if "added_mass" in self.components:
            parts["added_mass"] = added_mass_wrench(bm, self.rho)
        RT = np.swapaxes(R, -1, -2)

        def to_body_O(w_wing):
            x = w_wing.reshape(2, K, 2, 3)
            y = np.matmul(x, RT)  # rows: F_B, τ_B (about the hinge)
            F = y[:, :, 0].sum(axis=0)
            T = y[:, :, 1].sum(axis=0)
            # about O: τ_O = τ_H + r_b × F, r_b × F = l_b (F_y, −F_x, 0)
            T[:, 0] += l_b * F[:, 1]
            T[:, 1] -= l_b * F[:, 0]
            return np.concatenate([F, T], axis=-1)

        if not parts:
            total = np.zeros((K, 6))
            return (total, {}) if per_component else total
        if per_component:
            comps = {name: to_body_O(x) for name, x in parts.items()}
            return sum(comps.values()), comps
        return to_body_O(sum(parts.values()))

    # -- equations of motion ------------------------------------------------------------------
    def rhs(self, j, X) -> np.ndarray:
        """(K,13) time derivative of the states ``X`` (K,13) at phase index ``j`` (int or (K,)).

        Evaluated by the fused path (``flight.fused``: both wings' strips in one set of array
        operations, from tables built once per model), equal to :meth:`rhs_reference` to
        rounding (tests/test_flight_fused.py); the reference where :meth:`uses_fused` says no."""
        if not self.uses_fused():
            return self.rhs_reference(j, X)
        return fused_rhs(self, j, X)

    def rhs_reference(self, j, X) -> np.ndarray:
        """:meth:`rhs` term by term, through :meth:`aero_wrench_reference` (the formulation the
        fused path is checked against)."""
        X = np.atleast_2d(X)
        quat = X[:, 3:7]
        V = X[:, 7:10]
        w = X[:, 10:13]
        R_BE = quat_to_matrix(quat)
        g_B = self.g_m_s2 * R_BE[:, 2, :]
        aero = self.aero_wrench_reference(j, V, w)
        S, Sd, Sdd, J, C, H = self.S[j], self.Sd[j], self.Sdd[j], self.J[j], self.C[j], self.H[j]
        wxV = cross(w, V)
        m = self.mass_kg
        F = aero[:, :3] + m * (g_B - wxV) - (cross(w, cross(w, S) + 2.0 * Sd) + Sdd)
        if np.ndim(j) == 0:
            Jw, Cw = w @ J.T, w @ C.T
        else:
            Jw, Cw = np.einsum("kij,kj->ki", J, w), np.einsum("kij,kj->ki", C, w)
        T = aero[:, 3:] + cross(np.broadcast_to(S, w.shape), g_B - wxV) - (cross(w, Jw) + 2.0 * Cw + H)
        FT = np.concatenate([F, T], axis=-1)
        Minv = self.mass_matrix_inv[j]
        acc = FT @ Minv.T if np.ndim(j) == 0 else np.einsum("kij,kj->ki", Minv, FT)
        pos_dot = np.einsum("kij,kj->ki", R_BE, V)
        qw, qx, qy, qz = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
        p, q, r = w[:, 0], w[:, 1], w[:, 2]
        out = np.empty_like(X)
        out[:, :3] = pos_dot
        out[:, 3] = -0.5 * (qx * p + qy * q + qz * r)
        out[:, 4] = 0.5 * (qw * p + qy * r - qz * q)
        out[:, 5] = 0.5 * (qw * q + qz * p - qx * r)
        out[:, 6] = 0.5 * (qw * r + qx * q - qy * p)
        out[:, 7:] = acc
        return out

    # -- conserved quantities (vacuum checks) -----------------------------------------------------
    def momenta_earth(self, j, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Linear momentum (K,3), angular momentum about the earth origin (K,3), both in E, and
        the centre of mass of body + wings in E (K,3), at phase index ``j`` (int)."""
        X = np.atleast_2d(X)
        R_BE = quat_to_matrix(X[:, 3:7])
        pos, V, w = X[:, :3], X[:, 7:10], X[:, 10:13]
        S, J, Sd, h_rel = self.S[j], self.J[j], self.Sd[j], self.h_rel[j]
        M = self.mass_kg
        p_B = M * V + cross(w, S) + Sd
        # About O: Σ m ρ × (V + ω × ρ + ρ̇) = S × V + J ω + h_rel (the body part: s_b × V + J_b ω).
        h_O_B = cross(S, V) + np.einsum("ij,kj->ki", J, w) + h_rel
        p_E = np.einsum("kij,kj->ki", R_BE, p_B)
        h_E = np.einsum("kij,kj->ki", R_BE, h_O_B) + cross(pos, p_E)
        cm_E = pos + np.einsum("kij,j->ki", R_BE, S) / M
        return p_E, h_E, cm_E

    # -- 8-state form -------------------------------------------------------------------------------
    def state13(self, x8, psi=0.0, position=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(K,13) full states from (K,8) ``(u, v, w, p, q, r, φ, θ)`` at heading ``psi``."""
        x8 = np.atleast_2d(np.asarray(x8, dtype=float))
        K = x8.shape[0]
        quat = euler_to_quat(x8[:, 6], x8[:, 7], np.broadcast_to(psi, (K,)))
        return np.concatenate([np.broadcast_to(np.asarray(position, float), (K, 3)), quat, x8[:, :6]], axis=-1)

    @staticmethod
    def state8(X) -> np.ndarray:
        """(K,8) ``(u, v, w, p, q, r, φ, θ)`` of full states (K,13)."""
        X = np.atleast_2d(X)
        e = quat_to_euler(X[:, 3:7])
        return np.concatenate([X[:, 7:13], e[:, :2]], axis=-1)

    def rhs8(self, j, x8) -> np.ndarray:
        """(K,8) time derivative of the 8 states (Euler-angle kinematics for φ̇, θ̇)."""
        x8 = np.atleast_2d(x8)
        d = self.rhs(j, self.state13(x8))
        phi, theta = x8[:, 6], x8[:, 7]
        p, q, r = x8[:, 3], x8[:, 4], x8[:, 5]
        phi_dot = p + (q * np.sin(phi) + r * np.cos(phi)) * np.tan(theta)
        theta_dot = q * np.cos(phi) - r * np.sin(phi)
        return np.concatenate([d[:, 7:13], phi_dot[:, None], theta_dot[:, None]], axis=-1)

    def state_scales(self) -> np.ndarray:
        """(8,) the scale of each of ``STATE8``: U for velocities, n [1/s] for rates, 1 rad."""
        U = self.reference_speed_m_s
        n = self.freq_hz
        return np.array([U, U, U, n, n, n, 1.0, 1.0])

