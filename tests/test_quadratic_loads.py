"""rig/quadratic_loads.py: the added mass and the inertia as one matrix times nine functions of time."""

from __future__ import annotations

import numpy as np
import pytest

from robowing.rig.added_mass import added_mass_sums_from_moments, added_mass_wrench
from robowing.rig.blade import BladeMotion
from robowing.rig.body_loads import inertia_wrench_wing, mass_properties_from_moments
from robowing.rig.exact_span import UNIT_STRIP, added_mass_matrix, inertia_matrix
from robowing.rig.quadratic_loads import quadratic_basis, quadratic_load_matrix
from robowing.rig.span_moments import planform_moments


def _rates(n=200, seed=5):
    rng = np.random.default_rng(seed)
    return rng.normal(scale=3.0, size=(n, 3)), rng.normal(scale=20.0, size=(n, 3))


def _product(M, omega, omega_dot):
    return (M @ quadratic_basis(np.ascontiguousarray(omega.T), np.ascontiguousarray(omega_dot.T))).T


def test_the_matrix_times_the_basis_is_the_loads_own_formula_on_random_rates(wing):
    # Against the component functions evaluated sample by sample on rates the probes never saw.
    omega, omega_dot = _rates()
    x0 = wing.rotation_axis_chord_fraction
    moments = planform_moments(wing)
    sums = added_mass_sums_from_moments(moments, x0, 880.0)
    zero = np.zeros_like(omega)
    direct_am = added_mass_wrench(BladeMotion(zero, zero, omega, omega_dot, UNIT_STRIP.r_m, UNIT_STRIP.chord_m, UNIT_STRIP.width_m, x0), 1.0, sums)
    got_am = _product(added_mass_matrix(sums, x0), omega, omega_dot)
    assert np.abs(got_am - direct_am).max() <= 1e-14 * np.abs(direct_am).max()
    mass = mass_properties_from_moments(wing, moments)
    direct_in = inertia_wrench_wing(omega, omega_dot, zero, mass)
    got_in = _product(inertia_matrix(mass), omega, omega_dot)
    assert np.abs(got_in - direct_in).max() <= 1e-14 * np.abs(direct_in).max()


def test_a_hand_written_quadratic_form_is_read_off_exactly():
    # A load whose matrix is known on paper: W = (ω̇_x, 2ω_y², 3ω_x ω_z, −ω_y ω_z, ω̇_z + ω_x², 0).
    def load(w, wd):
        return np.stack([wd[:, 0], 2 * w[:, 1] ** 2, 3 * w[:, 0] * w[:, 2], -w[:, 1] * w[:, 2], wd[:, 2] + w[:, 0] ** 2, 0 * w[:, 0]], axis=1)

    M = quadratic_load_matrix(load)
    want = np.zeros((6, 9))
    want[0, 0] = 1.0  # ω̇_x
    want[1, 4] = 2.0  # ω_y²
    want[2, 7] = 3.0  # ω_x ω_z
    want[3, 8] = -1.0  # ω_y ω_z
    want[4, 2], want[4, 3] = 1.0, 1.0  # ω̇_z, ω_x²
    np.testing.assert_array_equal(M, want)


@pytest.mark.parametrize("load", [lambda w, wd: w, lambda w, wd: np.tile(wd[:, :1] * w[:, :1], (1, 6))])
def test_a_load_outside_the_form_is_not_reproduced(load):
    # Linear in ω, or a ω̇·ω product: the nine probes cannot represent it, and M b says so.
    def six(w, wd):
        out = np.asarray(load(w, wd))
        return np.concatenate([out, out], axis=1)[:, :6]

    omega, omega_dot = _rates(50, seed=9)
    assert np.abs(_product(quadratic_load_matrix(six), omega, omega_dot) - six(omega, omega_dot)).max() > 1e-3
