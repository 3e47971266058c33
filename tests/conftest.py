"""Shared fixtures: the default wing and fluids, and a quick way to play a run."""

from __future__ import annotations

import os
import signal

import pytest

from robowing.experiments.condition import RunCondition
from robowing.kinematics.stroke_average import window_mean
from robowing.kinematics.trajectory import build_trajectory
from robowing.rig.fluid import load_fluid
from robowing.rig.model import AERO_COMPONENTS, RigConfig, simulate
from robowing.rig.wing import load_wing


@pytest.fixture(scope="session")
def wing():
    return load_wing()


@pytest.fixture(scope="session")
def oil():
    return load_fluid("oil")


@pytest.fixture(scope="session")
def air():
    return load_fluid("air")


def play_pair(axis, freq_hz, omega_deg_s, wing, fluid, components=AERO_COMPONENTS, sample_rate_hz=400.0, n_strips=40, velocity_m_s=0.0):
    """(result, stroke-averaged pair wrench (6,) over the measured stroke) of a short run."""
    cond = RunCondition(
        axis=axis, freq_hz=freq_hz, omega_deg_s=omega_deg_s, velocity_m_s=velocity_m_s, n_trailing=0, sample_rate_hz=sample_rate_hz
    )
    spec = cond.motion()
    traj = build_trajectory(spec)
    res = simulate(traj, wing, fluid, RigConfig(n_strips=n_strips, components=tuple(components)))
    mean = window_mean(traj.t_s, res.pair(), spec.measured_start_s, spec.measured_end_s)
    return res, mean


def protocol_toml(
    name: str, seed: int, sweeps: str, *, sample_rate_hz: float = 125.0, noise: bool = True, repeats: int = 1, n_symmetric: int = 2
) -> str:
    """A small protocol file's text: the fixed tables of a short oil run with air tare, then
    ``sweeps`` (the ``[[sweep]]`` tables, as TOML text)."""
    repeat_line = f"repeats = {repeats}\n" if repeats != 1 else ""
    return f"""
[protocol]
name = "{name}"
seed = {seed}
{repeat_line}
[rig]
wing = "cheng_deng_2010"
fluid = "oil"

[timing]
n_symmetric = {n_symmetric}
n_measured = 1
n_trailing = 0
sample_rate_hz = {sample_rate_hz}

[sensor]
file = "nano17_si25_025"
noise = {"true" if noise else "false"}

[tare]
fluid = "air"

{sweeps}"""


class LosesSignal:
    """Sends this process ``signum`` (SIGTERM by default) from its ``__del__``, whose Python code
    then goes on: the handler runs there, inside the ``__del__``, where its exception cannot
    propagate (Python prints "Exception ignored in …" and continues) — as when the garbage
    collector releases a Dask future the moment the signal arrives."""

    def __init__(self, signum: int = signal.SIGTERM):
        self.signum = signum

    def __del__(self):
        os.kill(os.getpid(), self.signum)
        for _ in range(1000):  # the interpreter checks for signals at this loop's jumps
            pass
