"""The fused free-flight right-hand side (flight/fused.py) against the component-wise reference.

``FlightModel.rhs`` and ``aero_wrench`` run the fused path: both wings' strips in one set of
array operations, the affine flow and the quadratic added-mass and rigid-body terms from tables
built per model. ``rhs_reference`` and ``aero_wrench_reference`` build each wing's
``rig.blade.BladeMotion`` and call the rig's components one by one. The two are separate
formulations of the same equations (the fused quadratic tables are written in an algebra of
forms, not read off the reference), so agreement to rounding on random states is a check of both.
"""

from __future__ import annotations

import numpy as np
import pytest

from robowing.kinematics.config import data_dir
from robowing.flight.ensemble import stacked_model
from robowing.flight.fused import _folded_coefficients
from robowing.flight.model import FlightModel
from robowing.rig.coefficients import coefficient_set
from robowing.rig.species import load_species

TOL = 1e-12  # of each group of columns' scale over the batch


def _random_states(model: FlightModel, K: int, seed: int) -> np.ndarray:
    """(K,13) states well off the hover: velocities of the order of the wing speed scale, body
    rates of the wingbeat frequency, any attitude, quaternions not of unit norm (RK4's stages)."""
    rng = np.random.default_rng(seed)
    X = np.zeros((K, 13))
    X[:, :3] = rng.standard_normal((K, 3)) * 0.01
    X[:, 3:7] = rng.standard_normal((K, 4))
    X[:, 3:7] *= (1.0 + 0.05 * rng.standard_normal((K, 1))) / np.linalg.norm(X[:, 3:7], axis=1, keepdims=True)
    X[:, 7:10] = rng.standard_normal((K, 3)) * 0.3 * model.reference_speed_m_s
    X[:, 10:13] = rng.standard_normal((K, 3)) * 2.0 * model.freq_hz
    return X


def _assert_close(fused, ref, what: str):
    """Each group of columns (rhs: position, quaternion, V̇, ω̇; wrench: force, moment) within
    ``TOL`` of the group's largest value over the batch."""
    groups = [slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13)] if ref.shape[1] == 13 else [slice(0, 3), slice(3, 6)]
    assert np.all(np.isfinite(fused)), what
    for g in groups:
        scale = np.max(np.abs(ref[:, g]))
        err = np.max(np.abs(fused[:, g] - ref[:, g])) / (scale if scale > 0 else 1.0)
        assert err <= TOL, f"{what}, columns {g.start}-{g.stop - 1}: fused path differs from the reference by {err:.2e} of scale"


def _check_model(model: FlightModel, seed: int = 0, K: int = 7):
    X = _random_states(model, K, seed)
    rng = np.random.default_rng(seed + 1)
    for j in (0, 1, model.n_phase // 4 + 1, model.n_phase - 1):
        _assert_close(model.rhs(j, X), model.rhs_reference(j, X), f"rhs at phase {j}")
        _assert_close(model.aero_wrench(j, X[:, 7:10], X[:, 10:13]), model.aero_wrench_reference(j, X[:, 7:10], X[:, 10:13]), f"aero wrench at phase {j}")
    jj = rng.integers(0, model.n_phase, K)
    _assert_close(model.rhs(jj, X), model.rhs_reference(jj, X), "rhs, a phase per row")
    _assert_close(model.aero_wrench(jj, X[:, 7:10], X[:, 10:13]), model.aero_wrench_reference(jj, X[:, 7:10], X[:, 10:13]), "aero wrench, a phase per row")
    # the body at rest at the reversal, where the strip flow is the wing's own
    X0 = model.state13(np.zeros((1, 8)))
    _assert_close(model.rhs(0, X0), model.rhs_reference(0, X0), "rhs of the still body")


@pytest.fixture(scope="module")
def fly():
    return load_species("drosophila")


def test_fused_rhs_equals_the_component_wise_reference(fly):
    _check_model(FlightModel(fly, steps_per_wingbeat=16))


@pytest.mark.parametrize(
    "components",
    [(), ("translational",), ("rotational",), ("added_mass",), ("translational", "rotational"), ("rotational", "added_mass"), ("translational", "induced_flow"), ("rotational", "induced_flow")],
)
def test_fused_rhs_equals_reference_for_each_component_set(fly, components):
    _check_model(FlightModel(fly, components=components, steps_per_wingbeat=8, n_strips=12), seed=3)


def test_fused_rhs_equals_reference_in_a_vacuum_without_gravity(fly):
    _check_model(FlightModel(fly, components=(), gravity=False, steps_per_wingbeat=8, n_strips=12), seed=4)


@pytest.mark.parametrize("aero", ["dickinson1999", "helmbold_momentum", "helmbold_lifting_line"])
def test_fused_rhs_equals_reference_for_each_aerodynamic_model(fly, aero):
    m = FlightModel(fly, steps_per_wingbeat=8, n_strips=16, aero_model=aero)
    _check_model(m, seed=5)


def test_fused_rhs_equals_reference_with_a_frozen_wake(fly):
    m = FlightModel(fly, steps_per_wingbeat=8, n_strips=16, aero_model="helmbold_momentum")
    rng = np.random.default_rng(7)
    U = m.reference_speed_m_s
    wake = {s: (0.2 * U * rng.standard_normal((m.n_phase, 3)), 0.2 * U / m.wing.length_m * rng.standard_normal((m.n_phase, 3))) for s in ("right", "left")}
    _check_model(m.with_wake(wake), seed=8)
    _check_model(FlightModel(fly, components=("rotational", "added_mass"), steps_per_wingbeat=8, n_strips=16, wake_flow=wake), seed=9)


def test_fused_rhs_equals_reference_for_measured_kinematics_and_a_wing_outline():
    sp = load_species("drosophila").with_kinematics("measured")
    assert sp.kinematics is not None and sp.kinematics.deviation is not None
    _check_model(FlightModel(sp, steps_per_wingbeat=8, n_strips=16), seed=10)
    _check_model(FlightModel(sp.with_(stroke_plane_angle_rad=0.3), steps_per_wingbeat=8, n_strips=16), seed=15)
    sp = load_species("drosophila").with_wing_shape(str(data_dir() / "wings" / "ellipse_fourier_example.ini"))
    assert np.ndim(FlightModel(sp, steps_per_wingbeat=8, n_strips=16).x0_hat) == 1  # the axis varies along the span
    _check_model(FlightModel(sp, steps_per_wingbeat=8, n_strips=16), seed=11)


def test_fused_rhs_equals_reference_on_stacked_controls(fly):
    """The ensemble's stacked tables (one row block per set of controls, a phase per row): the
    model flies them by the reference path (``FlightModel.uses_fused``); the fused functions
    give the same there too."""
    from robowing.flight.fused import fused_aero_wrench, fused_rhs

    m = FlightModel(fly, steps_per_wingbeat=8, n_strips=16)
    c0 = m.controls
    controls = [c0, c0.with_offsets(right={"stroke_amplitude_rad": 0.05}), c0.with_offsets(left={"alpha_mid_rad": -0.04})]
    ms, base = stacked_model(m, controls)
    assert m.uses_fused() and not ms.uses_fused()
    X = _random_states(m, 3, 12)
    for j in (0, 5):
        ref = ms.rhs_reference(base + j, X)
        np.testing.assert_array_equal(ms.rhs(base + j, X), ref)
        _assert_close(fused_rhs(ms, base + j, X), ref, f"stacked rhs at phase {j}")
        _assert_close(fused_aero_wrench(ms, base + j, X[:, 7:10], X[:, 10:13]), ms.aero_wrench_reference(base + j, X[:, 7:10], X[:, 10:13]), f"stacked aero wrench at phase {j}")
    # the copy builds its own tables; the original's are untouched
    X1 = _random_states(m, 2, 13)
    _assert_close(m.rhs(3, X1), m.rhs_reference(3, X1), "the original model after stacking")


def test_fused_rhs_equals_reference_on_a_batch_larger_than_a_pass(fly):
    """A batch over ``fused.CHUNK`` states goes in blocks: the same numbers, shared phase or one per row."""
    from robowing.flight.fused import CHUNK

    m = FlightModel(fly, steps_per_wingbeat=8, n_strips=12)
    K = 2 * CHUNK + 3
    X = _random_states(m, K, 17)
    jj = np.random.default_rng(18).integers(0, m.n_phase, K)
    _assert_close(m.rhs(4, X), m.rhs_reference(4, X), "rhs, a large batch")
    _assert_close(m.rhs(jj, X), m.rhs_reference(jj, X), "rhs, a large batch, a phase per row")
    _assert_close(m.aero_wrench(jj, X[:, 7:10], X[:, 10:13]), m.aero_wrench_reference(jj, X[:, 7:10], X[:, 10:13]), "aero wrench, a large batch")


def test_fused_tables_follow_a_changed_induced_velocity(fly):
    m = FlightModel(fly, steps_per_wingbeat=8, n_strips=12, aero_model="helmbold_momentum")
    X = _random_states(m, 3, 14)
    a = m.aero_wrench(2, X[:, 7:10], X[:, 10:13])
    m.induced_velocity_m_s *= 1.5
    b = m.aero_wrench(2, X[:, 7:10], X[:, 10:13])
    assert np.max(np.abs(a - b)) > 1e-3 * np.max(np.abs(a))
    _assert_close(b, m.aero_wrench_reference(2, X[:, 7:10], X[:, 10:13]), "after changing the induced velocity")


@pytest.mark.parametrize("name", ["dickinson1999", "helmbold_blasius"])
def test_folded_coefficient_kernels_equal_the_coefficient_sets(name):
    cs = coefficient_set(name, 3.0, 150.0)
    kernel = _folded_coefficients(cs)
    assert kernel is not None
    alpha = np.concatenate([np.linspace(-np.pi, np.pi, 2001), [0.0, -0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi]])
    off = np.pi / 2 - np.abs(alpha)
    cl_k, cd_k = kernel(np.abs(off), np.copysign(1.0, alpha) * np.sign(off))
    cl, cd = cs.lift_drag(alpha)
    assert np.max(np.abs(cl_k - cl)) < 1e-14 and np.max(np.abs(cd_k - cd)) < 1e-14


def test_fused_path_flies_the_same_wingbeat_as_the_reference(fly):
    """One wingbeat of the stroboscopic map through either right-hand side."""
    from robowing.flight.floquet import rk4_periods
    from robowing.flight.hover import normalise_quaternions

    m = FlightModel(fly, steps_per_wingbeat=16)
    X0 = m.state13(np.array([[0.01, -0.02, 0.005, 3.0, -2.0, 1.0, 0.02, -0.03]]))
    a = rk4_periods(m.rhs, X0, m.period_s, m.steps_per_wingbeat, 1, normalise_quaternions)
    b = rk4_periods(m.rhs_reference, X0, m.period_s, m.steps_per_wingbeat, 1, normalise_quaternions)
    assert np.max(np.abs(a - b)[0, 3:] / np.maximum(np.abs(b[0, 3:]), 1e-3)) < 1e-10


def test_a_flown_model_pickles_for_the_ensemble_workers(fly):
    """fly_ensemble(workers > 1) sends the trimmed model to other processes: its fused tables
    (a cache holding functions) stay behind and are rebuilt there."""
    import pickle

    m = FlightModel(fly, steps_per_wingbeat=8, n_strips=12)
    X = _random_states(m, 2, 16)
    a = m.rhs(1, X)
    m2 = pickle.loads(pickle.dumps(m))
    assert "_fused_cache" not in m2.__dict__
    np.testing.assert_array_equal(m2.rhs(1, X), a)
