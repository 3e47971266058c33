"""The vectorised force model equals a plain-loop scalar reference to 1e-9."""

from __future__ import annotations

import numpy as np
import pytest

from robowing.kinematics.motion_spec import MotionSpec
from robowing.kinematics.trajectory import trajectory_at
from robowing.rig.model import COMPONENTS, RigConfig, simulate
from robowing.rig.reference import reference_wrench


@pytest.mark.parametrize("side", ["right", "left"])
def test_vectorised_model_equals_scalar_reference(side, wing, oil):
    # Rotation about a non-principal axis and a translation at once exercise every term.
    spec = MotionSpec(freq_hz=0.4, omega_stroke_rad_s=(0.1, 0.05, -0.08), velocity_stroke_m_s=(0.01, -0.02, 0.005), sample_rate_hz=40)
    # Sample times off the exact reversals, where the fitted C_L (0.10 at 90°) changes sign.
    t = np.linspace(0.0, spec.duration_s, 41) + 0.0123
    traj = trajectory_at(spec, t)
    cfg = RigConfig(n_strips=8, chunk_samples=16)
    fast = simulate(traj, wing, oil, cfg, sides=(side,)).wrench_stroke[side]
    slow = reference_wrench(traj, wing, oil, side, cfg)
    assert set(fast) == set(slow) == set(COMPONENTS)
    for c in COMPONENTS:
        scale = np.abs(slow[c]).max()
        assert scale > 0, c
        assert np.abs(fast[c] - slow[c]).max() <= 1e-9 * scale, c


@pytest.mark.parametrize(
    "omega, velocity, stroke_phase_rad",
    [
        ((0.1, 0.0, -0.08), (0.0, 0.0, 0.0), 1.2),  # turning only: the wake's past from the run's quarter-stroke grid
        ((0.0, 0.0, 0.0), (0.01, -0.02, 0.0), -0.4),  # translating only: likewise
        ((0.1, 0.05, 0.0), (0.01, 0.0, 0.0), 1.2),  # both: no grid with the run, the wake builds its own
    ],
)
def test_wake_past_is_the_previous_mid_half_stroke_for_any_stroke_phase(omega, velocity, stroke_phase_rad, wing, oil):
    """The reference evaluates the motion at each sample's previous mid-half-stroke itself; the
    vectorised wake reads it off a quarter-stroke grid, which must sit on the stroke's own
    reversals whatever its phase (off the cos stroke's grid it was up to a tenth of a stroke
    off)."""
    from dataclasses import replace

    base = MotionSpec(freq_hz=0.4, omega_stroke_rad_s=omega, velocity_stroke_m_s=velocity, sample_rate_hz=40)
    spec = replace(base, stroke=replace(base.stroke, phase_rad=stroke_phase_rad))
    traj = trajectory_at(spec, np.linspace(0.0, spec.duration_s, 41) + 0.0123)
    assert (traj.quarter_strokes is None) == bool(np.any(omega) and np.any(velocity))
    cfg = RigConfig(n_strips=8, components=("translational", "wake"), span_integration="strips")
    fast = simulate(traj, wing, oil, cfg, sides=("right",)).wrench_stroke["right"]["wake"]
    slow = reference_wrench(traj, wing, oil, "right", cfg)["wake"]
    assert np.abs(slow).max() > 0
    assert np.abs(fast - slow).max() <= 1e-9 * np.abs(slow).max()
