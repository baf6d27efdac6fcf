"""Percolation laws against hand-computed values and their limits (thesis eqs. 2.12, 5.1, 5.5.3, 6.4,
6.25, 7.15)."""
import math
from types import SimpleNamespace

import pytest

from granflow.closures.percolation import LAWS, concentration_factor, percolation_velocity
from granflow.schema import PERCOLATION

DF, DC, G = 1.16e-3, 2.24e-3, 9.81
R = DF / DC


def params(**kw):
    base = {k: p.default for k, p in PERCOLATION.items()}
    base.update(kw)
    return SimpleNamespace(**base)


def v(name, shear, omega, **kw):
    return float(percolation_velocity(name, shear, omega, DF, DC, G, params(**kw)))


@pytest.mark.parametrize("shear,omega", [(1.0, 0.0), (5.0, 0.2), (20.0, 0.7)])
def test_thesis_linear(shear, omega):
    assert math.isclose(v("thesis_linear", shear, omega, K=2.0), 2.0 * DC * (1 - omega) * (1 - R) * shear)


@pytest.mark.parametrize("shear,omega", [(1.0, 0.0), (5.0, 0.2), (20.0, 0.6)])
def test_thesis_K_of_omega(shear, omega):
    x = 7.9 * (1 - omega) - 2.4
    K = 0.5 * (x + math.sqrt(x * x + 0.05 ** 2))        # the smooth floor
    assert math.isclose(K, max(x, 0.0), rel_tol=2e-3)   # = the plain K away from the floor
    assert math.isclose(v("thesis_K_of_omega", shear, omega), K * DC * (1 - omega) * (1 - R) * shear,
                        rel_tol=1e-12)


def test_K_floored_at_zero():
    # 7.9 (1 - omega) - 2.4 < 0 for omega > 0.696: K ~ 0 (smooth floor: below 1e-3 of K(0)), no percolation
    K0 = 7.9 - 2.4
    assert 0 <= v("thesis_K_of_omega", 10.0, 0.8) < 1e-3 * K0 * DC * 0.2 * (1 - R) * 10.0
    assert v("thesis_K_of_omega", 10.0, 0.9) < v("thesis_K_of_omega", 10.0, 0.8)


@pytest.mark.parametrize("shear,omega", [(0.5, 0.1), (5.0, 0.2), (40.0, 0.5)])
def test_thesis_power(shear, omega):
    reduced = shear * math.sqrt(DC / G)
    expect = 2.0 * DC * (1 - omega) * (1 - R) * shear * reduced ** 0.5
    assert math.isclose(v("thesis_power", shear, omega, K=2.0, exponent=1.5), expect)


@pytest.mark.parametrize("shear,omega", [(0.5, 0.1), (5.0, 0.2), (40.0, 0.5)])
def test_cage_theory(shear, omega):
    A, k, m, eps = 0.7, 1.2, 3.0, 0.4
    gap = 1 - k * R
    h = 2 / 3 * DC * eps / (1 - eps)
    P = math.exp(-DF / h)
    reduced = shear * math.sqrt(DC / G)
    vstar = A * gap ** m / ((1 + R) * (1 - P) + reduced * gap ** (m / 2) * P)
    assert math.isclose(v("cage_theory", shear, omega), shear * DC * vstar * (1 - omega))


def test_cage_theory_zero_when_fines_too_large():
    # k d* >= 1: d* = 0.9 with k = 1.2 -> no percolation
    assert float(percolation_velocity("cage_theory", 5.0, 0.2, 0.9e-3, 1e-3, G, params())) == 0.0


@pytest.mark.parametrize("shear,omega", [(0.5, 0.1), (5.0, 0.2), (40.0, 0.5)])
def test_bridgwater(shear, omega):
    assert math.isclose(v("bridgwater", shear, omega), shear * DC * math.exp(-8 * R) * (1 - omega))


@pytest.mark.parametrize("name", sorted(LAWS))
def test_zero_at_pure_fines_and_at_rest(name):
    assert v(name, 5.0, 1.0) == 0.0
    assert abs(v(name, 0.0, 0.3)) < 1e-15


@pytest.mark.parametrize("name", sorted(LAWS))
def test_critical_fraction_form(name):
    omega_c = 4 / (4 + 1 / R)
    assert math.isclose(float(concentration_factor(0.1, R, "critical_fraction")), 1 - 0.1 / omega_c)
    assert v(name, 5.0, omega_c + 0.01, concentration="critical_fraction") == 0.0
    assert v(name, 5.0, 0.05, concentration="critical_fraction") > 0.0
