"""Periodic waveforms for the stroke angle φ and the wing rotation ψ, with analytic derivatives.

All waveforms are functions of non-dimensional time t̂ = n t with period 1, built on the
phase θ = 2π t̂ + phase:

- ``sinusoid``: ``A sin θ`` (the paper's 65° cos / 60° sin strokes).
- ``square`` (rotation, Berman & Wang 2007, J Fluid Mech 582:153): ``A tanh(K sin θ) / tanh K``,
  K > 0; K → 0 is a sinusoid, large K a square wave with fast flips.
- ``triangle`` (stroke, Berman & Wang 2007): ``A asin(K sin θ) / asin K``, 0 < K < 1; K → 0 is a
  sinusoid, K → 1 a triangle wave with constant-speed translation.

Derivatives are with respect to t̂; multiply by n (and n²) for time derivatives. A waveform is
validated when built: finite parameters, shape in range, finite values and derivatives over a
period (periodicity holds by construction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robowing.kinematics.config import InputError, require_choice, require_range
from robowing.kinematics.trig import sin_cos

__all__ = ["Waveform", "sinusoid", "WAVEFORM_KINDS"]

WAVEFORM_KINDS = ("sinusoid", "square", "triangle")
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Waveform:
    """``offset + A · shape(2π t̂ + phase)``; angles in rad.

    Attributes: ``kind`` (one of WAVEFORM_KINDS), ``amplitude_rad`` (A, half peak-to-peak),
    ``phase_rad``, ``shape`` (K, ignored by ``sinusoid``), ``offset_rad``.
    """

    kind: str
    amplitude_rad: float
    phase_rad: float = 0.0
    shape: float = 0.0
    offset_rad: float = 0.0

    def __post_init__(self):
        require_choice("waveform.kind", self.kind, WAVEFORM_KINDS)
        require_range("waveform.amplitude_rad", self.amplitude_rad, 0.0, math.pi, unit="rad")
        require_range("waveform.phase_rad", self.phase_rad, -TWO_PI, TWO_PI, unit="rad")
        require_range("waveform.offset_rad", self.offset_rad, -math.pi, math.pi, unit="rad")
        if self.kind == "square":
            require_range("waveform.shape", self.shape, 0.0, 50.0, low_open=True)
        elif self.kind == "triangle":
            require_range("waveform.shape", self.shape, 0.0, 0.999, low_open=True)
        t = np.linspace(0.0, 1.0, 257)
        if not all(np.all(np.isfinite(x)) for x in self.evaluate(t)):
            raise InputError(f"waveform {self.kind}: values or derivatives not finite over a period")

    def last_reversal(self, t_hat) -> np.ndarray:
        """Non-dimensional time of the latest extremum (stroke reversal) at or before ``t_hat``.

        Every waveform here is a function of ``sin θ``, so its extrema sit at θ = π/2 + kπ.
        """
        return self.reversal_time(self.reversal_index(t_hat))

    def reversal_index(self, t_hat) -> np.ndarray:
        """The whole number k (as floats) of the latest extremum at or before ``t_hat``, at θ =
        π/2 + kπ (:meth:`last_reversal` is :meth:`reversal_time` of it)."""
        theta = TWO_PI * np.asarray(t_hat, dtype=float) + self.phase_rad
        return np.floor((theta - math.pi / 2) / math.pi + 1e-12)

    def reversal_time(self, k) -> np.ndarray:
        """Non-dimensional time of the extremum k (:meth:`reversal_index`)."""
        return (math.pi / 2 + k * math.pi - self.phase_rad) / TWO_PI

    def evaluate(self, t_hat) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle [rad], d/dt̂ [rad], d²/dt̂² [rad]) at non-dimensional times ``t_hat``."""
        theta = TWO_PI * np.asarray(t_hat, dtype=float) + self.phase_rad
        sin_t, cos_t = sin_cos(theta)  # one vectorised tangent for both (kinematics.trig)
        x, dx, ddx = sin_t, TWO_PI * cos_t, -(TWO_PI**2) * sin_t
        A, K = self.amplitude_rad, self.shape
        if self.kind == "sinusoid":  # g = x: the chain rule's factors are 1 and 0 (the same numbers)
            return self.offset_rad + A * x, A * dx, A * ddx
        if self.kind == "square":
            th = np.tanh(K * x)
            sech2 = 1.0 - th**2
            norm = 1.0 / math.tanh(K)
            g, dg, ddg = norm * th, norm * K * sech2, norm * (-2.0 * K**2 * th * sech2)
        else:  # triangle
            q = 1.0 - (K * x) ** 2
            norm = 1.0 / math.asin(K)
            g, dg, ddg = norm * np.arcsin(K * x), norm * K / np.sqrt(q), norm * K**3 * x / q**1.5
        value = self.offset_rad + A * g
        d1 = A * dg * dx
        d2 = A * (ddg * dx**2 + dg * ddx)
        return value, d1, d2


def sinusoid(amplitude_rad: float, form: str = "sin", phase_rad: float = 0.0) -> Waveform:
    """``A sin(2πt̂ + phase)`` or, with ``form="cos"``, ``A cos(2πt̂ + phase)``."""
    require_choice("waveform.form", form, ["sin", "cos"])
    extra = math.pi / 2 if form == "cos" else 0.0
    return Waveform("sinusoid", amplitude_rad, phase_rad=phase_rad + extra)
