"""Translational force coefficients: the published fits, as pluggable coefficient sets.

A coefficient set maps a signed angle of attack ``alpha_rad`` (any shape) to ``C_L`` and
``C_D``. The published fits cover 0°–90°; we extend them by the flat-plate symmetries
(``C_L`` odd and ``C_D`` even in α; flow from the trailing edge, ``|α| > 90°``, mirrors about
90° with the lift reversed) so that a wing seeing a reversed flow near stroke reversal gets a
finite, continuous force instead of an extrapolated polynomial.

Analysis code may import this module: the coefficient fits are parameters of the model, not
the force model itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from robowing.kinematics.config import InputError
from robowing.kinematics.trig import sin_cos

__all__ = [
    "CoefficientSet", "Dickinson1999", "HelmboldBlasius", "COEFFICIENT_SETS", "coefficient_set", "normal_coefficient",
    "normal_slope", "helmbold_lift_slope", "blasius_friction_drag",
]  # fmt: skip


class CoefficientSet(Protocol):
    """What the force model needs from a coefficient set."""

    name: str

    def lift(self, alpha_rad) -> np.ndarray: ...

    def drag(self, alpha_rad) -> np.ndarray: ...

    def lift_slope(self, alpha_rad) -> np.ndarray: ...

    def drag_slope(self, alpha_rad) -> np.ndarray: ...

    def lift_drag(self, alpha_rad) -> tuple[np.ndarray, np.ndarray]: ...


_CL_SHIFT = np.deg2rad(7.20)
_CD_SHIFT = np.deg2rad(9.82)
#: Dickinson 1999's fits, ``C_L = L0 + L1 sin(k_L α − 7.20°)``, ``C_D = D0 − D1 cos(k_D α − 9.82°)``:
#: (offset, amplitude, angle factor) of each; read by ``Dickinson1999`` and by the free-flight
#: model's fused kernel (``flight.fused``), so the published numbers stand in one place.
_CL_FIT = (0.225, 1.58, 2.13)
_CD_FIT = (1.92, 1.55, 2.04)


def _fold(alpha_rad):
    """Signed α → (|α| folded into [0, π/2], lift sign)."""
    a = np.asarray(alpha_rad, dtype=float)
    off = np.pi / 2 - np.abs(a)
    # Lift changes sign through 0 (+0 keeps the published C_L(0)) and through 90° (flow from
    # the trailing edge), where the sign is 0 and the fit's jump of 2 × C_L(90°) is split.
    return np.pi / 2 - np.abs(off), np.copysign(1.0, a) * np.sign(off)


@dataclass(frozen=True)
class Dickinson1999:
    """Dickinson, Lehmann & Sane (1999), Science 284:1954, robofly fits (α in degrees):

    ``C_L = 0.225 + 1.58 sin(2.13 α − 7.20)``, ``C_D = 1.92 − 1.55 cos(2.04 α − 9.82)``.
    (Some copies print 2.13 in C_D; 2.04 is the published value, see Sane & Dickinson 2001.)
    """

    name: str = "dickinson1999"

    def lift_drag(self, alpha_rad):
        """(C_L, C_D) in one pass (the force model's hot path), the fits written in radians:
        ``2.13 α − 7.20°`` and ``2.04 α − 9.82°`` on the folded angle."""
        folded, sign = _fold(alpha_rad)
        # kinematics.trig.sin_cos: one vectorised tangent, several times cheaper than numpy's
        # scalar float64 sin and cos (each fit needs one of the pair), within 3.3e-16.
        (l0, l1, kl), (d0, d1, kd) = _CL_FIT, _CD_FIT
        cl = sin_cos(kl * folded - _CL_SHIFT)[0]
        cl *= l1
        cl += l0
        cl *= sign
        cd = sin_cos(kd * folded - _CD_SHIFT)[1]
        cd *= -d1
        cd += d0
        return cl, cd

    def lift(self, alpha_rad):
        return self.lift_drag(alpha_rad)[0]

    def drag(self, alpha_rad):
        return self.lift_drag(alpha_rad)[1]

    def lift_slope(self, alpha_rad):
        """dC_L/dα per radian (on the 0°–90° branch)."""
        a_deg = np.rad2deg(np.asarray(alpha_rad, dtype=float))
        return 1.58 * 2.13 * np.cos(np.deg2rad(2.13 * a_deg - 7.20))

    def drag_slope(self, alpha_rad):
        """dC_D/dα per radian (on the 0°–90° branch)."""
        a_deg = np.rad2deg(np.asarray(alpha_rad, dtype=float))
        return 1.55 * 2.04 * np.sin(np.deg2rad(2.04 * a_deg - 9.82))


def helmbold_lift_slope(aspect_ratio: float, section_slope_rad: float = 2.0 * np.pi) -> float:
    """Lift-curve slope [1/rad] of a finite wing by Helmbold's (1942) extended lifting line::

        a = π A / (1 + sqrt(1 + (π A / a0)²))

    ``aspect_ratio`` A, ``section_slope_rad`` a0 (thin-aerofoil theory: 2π). Tends to a0 for
    A → ∞ and to Jones's slender-wing π A / 2 for A → 0.
    """
    pa = np.pi * float(aspect_ratio)
    return float(pa / (1.0 + np.sqrt(1.0 + (pa / float(section_slope_rad)) ** 2)))


def blasius_friction_drag(reynolds_number: float) -> float:
    """Laminar skin-friction drag coefficient of a flat plate at zero incidence, both faces
    wetted: ``C_f = 2 × 1.328 / √Re`` (Blasius 1908), on the plate's chord Reynolds number."""
    return float(2.0 * 1.328 / np.sqrt(float(reynolds_number)))


@dataclass(frozen=True)
class HelmboldBlasius:
    """Insect-scale translational coefficients: a normal-force flat plate whose lift-curve slope
    depends on the aspect ratio (Helmbold's lifting line) and whose drag at small incidence
    depends on the Reynolds number (Blasius skin friction)::

        C_L = a sin α cos α,   C_D = a sin² α + C_f cos² α

    ``a = helmbold_lift_slope(aspect_ratio)`` with the single-wing aspect ratio R²/S;
    ``C_f = blasius_friction_drag(reynolds_number)`` taken at zero incidence and scaled by the
    chordwise dynamic pressure (cos² α), so it vanishes with the flow normal to the plate. The
    normal-force form (the resultant normal to the plate, C_N = a sin α) is the one the
    revolving- and flapping-wing measurements support at these angles (Dickinson et al. 1999;
    Usherwood & Ellington 2002, J Exp Biol 205:1565; Wang, Birch & Dickinson 2004, J Exp Biol
    207:449) and the one Nabawy & Crowther (2014, J R Soc Interface 11:20131197) build their
    hover model on. Sources and parameters: ``data/models/aero.toml``; why: docs/aerodynamics.md.

    The set is *bound* to one wing and one Reynolds number (:meth:`bind`; the rig binds it per
    run and fluid, the free-flight model per species), so within a run it is Reynolds-independent
    and the force model's density scaling holds. Unbound (``aspect_ratio`` None) it refuses.
    """

    name: str = "helmbold_blasius"
    aspect_ratio: float | None = None  # single wing, R²/S
    reynolds_number: float | None = None
    section_slope_rad: float = 2.0 * np.pi
    reynolds_dependent: bool = True  # read by the rig: bind per fluid

    def bind(self, aspect_ratio: float, reynolds_number: float) -> "HelmboldBlasius":
        from robowing.kinematics.config import require_range

        require_range("helmbold_blasius aspect_ratio (R^2/S)", aspect_ratio, 0.5, 30.0)
        require_range("helmbold_blasius reynolds_number", reynolds_number, 1.0, 1e7)
        return HelmboldBlasius(self.name, float(aspect_ratio), float(reynolds_number), self.section_slope_rad)

    def _bound(self):
        if self.aspect_ratio is None or self.reynolds_number is None:
            raise InputError(f"coefficients = {self.name!r}: needs the wing's aspect ratio and the Reynolds number (bind them first)")
        return helmbold_lift_slope(self.aspect_ratio, self.section_slope_rad), blasius_friction_drag(self.reynolds_number)

    @property
    def lift_slope_rad(self) -> float:
        """a [1/rad]: the bound set's lift-curve slope."""
        return self._bound()[0]

    @property
    def friction_drag(self) -> float:
        """C_f: the bound set's zero-incidence drag."""
        return self._bound()[1]

    def lift_drag(self, alpha_rad):
        a, cf = self._bound()
        folded, sign = _fold(alpha_rad)
        s, c = np.sin(folded), np.cos(folded)
        return sign * (a * s * c), a * s * s + cf * c * c

    def lift(self, alpha_rad):
        return self.lift_drag(alpha_rad)[0]

    def drag(self, alpha_rad):
        return self.lift_drag(alpha_rad)[1]

    def lift_slope(self, alpha_rad):
        """dC_L/dα per radian (on the 0°–90° branch)."""
        a, _ = self._bound()
        return a * np.cos(2.0 * np.asarray(alpha_rad, dtype=float))

    def drag_slope(self, alpha_rad):
        """dC_D/dα per radian (on the 0°–90° branch)."""
        a, cf = self._bound()
        return (a - cf) * np.sin(2.0 * np.asarray(alpha_rad, dtype=float))


COEFFICIENT_SETS = {"dickinson1999": Dickinson1999(), "helmbold_blasius": HelmboldBlasius()}


def coefficient_set(name: str, aspect_ratio: float | None = None, reynolds_number: float | None = None) -> CoefficientSet:
    """The coefficient set called ``name``; a Reynolds- and aspect-ratio-dependent one bound to
    ``aspect_ratio`` (single wing, R²/S) and ``reynolds_number`` when both are given."""
    try:
        cs = COEFFICIENT_SETS[name]
    except KeyError:
        raise InputError(f"coefficients = {name!r}: must be one of {', '.join(COEFFICIENT_SETS)}") from None
    if getattr(cs, "reynolds_dependent", False) and aspect_ratio is not None and reynolds_number is not None:
        return cs.bind(aspect_ratio, reynolds_number)
    return cs


def normal_coefficient(cs: CoefficientSet, alpha_rad) -> np.ndarray:
    """Chord-normal force coefficient ``C_N = C_L cos α + C_D sin α``."""
    a = np.asarray(alpha_rad, dtype=float)
    return cs.lift(a) * np.cos(a) + cs.drag(a) * np.sin(a)


def normal_slope(cs: CoefficientSet, alpha_rad) -> np.ndarray:
    """``dC_N/dα`` per radian, analytically (≈ 2.89 rad⁻¹ at 30° with the Dickinson fits)."""
    a = np.asarray(alpha_rad, dtype=float)
    return (
        cs.lift_slope(a) * np.cos(a)
        - cs.lift(a) * np.sin(a)
        + cs.drag_slope(a) * np.sin(a)
        + cs.drag(a) * np.cos(a)
    )
