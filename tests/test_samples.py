"""Outlet samples (output/samples.py) cut from a known discharge curve: exact fines per sample."""
import math

import numpy as np
import pytest

from granflow.output import samples

# A discharge of 10 units of volume in 40 uneven steps, one of them ending at V = 6: omega = 0.2 for the
# first 6 units, 0.5 after (uniform within each step, so linear interpolation of F in V is exact).
V = np.concatenate([[0.0], np.cumsum(np.random.default_rng(1).uniform(0.1, 0.4, 40))])
V = np.sort(np.append(V * 10.0 / V[-1], 6.0))
F = np.interp(V, [0, 6, 10], [0, 1.2, 3.2])


def exact_fines(a, b):
    return np.interp(b, [0, 6, 10], [0, 1.2, 3.2]) - np.interp(a, [0, 6, 10], [0, 1.2, 3.2])


def test_equal_mass_samples_cut_everything_discharged():
    rows = samples.cut(V, F, "equal_mass", 5, sample_volume=1.0, fill_volume=20.0, density=2.0, omega0=0.25)
    assert len(rows) == 5
    assert [r["fraction_discharged"] for r in rows] == pytest.approx([0.1, 0.3, 0.5, 0.7, 0.9])
    assert [r["fraction_of_fill"] for r in rows] == pytest.approx([0.05, 0.15, 0.25, 0.35, 0.45])
    assert sum(r["mass"] for r in rows) == pytest.approx(2.0 * 10.0)
    for i, r in enumerate(rows):
        assert r["fines_fraction"] == pytest.approx(exact_fines(2 * i, 2 * i + 2) / 2, rel=1e-12)
        assert r["normalized_fines_fraction"] == pytest.approx(r["fines_fraction"] / 0.25)
        assert r["samples_mode"] == "equal_mass"


def test_fixed_volume_samples_are_complete_and_capped():
    rows = samples.cut(V, F, "fixed_volume", 18, sample_volume=3.0, fill_volume=20.0, density=1.0, omega0=0.25)
    assert len(rows) == 3                       # 10 units discharged: three complete samples of 3
    assert [r["fraction_discharged"] for r in rows] == pytest.approx([1.5 / 20, 4.5 / 20, 7.5 / 20])
    assert [r["fines_fraction"] for r in rows] == pytest.approx([exact_fines(3 * i, 3 * i + 3) / 3 for i in range(3)])
    assert len(samples.cut(V, F, "fixed_volume", 2, 3.0, 20.0, 1.0, 0.25)) == 2
    assert samples.cut(V, F, "fixed_volume", 18, 50.0, 20.0, 1.0, 0.25) == []   # not one complete sample


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="equal_mass"):
        samples.cut(V, F, "by_eye", 5, 1.0, 20.0, 1.0, 0.25)


def test_sample_statistics_by_hand():
    """sigma^2 about the known fraction (thesis eq. 4.1), Poole's random-mixture deviation and MI (eq. 4.3),
    against numbers worked by hand: fractions 0.1, 0.3 about 0.2 give sigma^2 = 0.01; p = 0.2, particle
    masses 1 and 8 mg, sample 1 g: sigma_R^2 = 0.2*0.8*(0.2*8e-6 + 0.8*1e-6)/1e-3 = 3.84e-4, so
    MI = sqrt(3.84e-4)/0.1 = 0.19596."""
    from granflow.output.samples import mixing_index, poole_random_deviation, sample_variance
    assert sample_variance([0.1, 0.3], 0.2) == pytest.approx(0.01, rel=1e-12)
    sigma_r = poole_random_deviation(0.2, 1e-3, 1e-6, 8e-6)
    assert sigma_r ** 2 == pytest.approx(3.84e-4, rel=1e-12)
    assert mixing_index([0.1, 0.3], 0.2, sigma_r) == pytest.approx(math.sqrt(3.84e-4) / 0.1, rel=1e-12)
    assert mixing_index([0.2, 0.2], 0.2, sigma_r) == float("inf")
