"""The nonlocal fluidity law (F1) in steady chute flow, against an independent finite-difference solution of
its one-dimensional problem: on a plane at zeta the stress ratio is tan(zeta) at every depth (statics), so
    xi^2 g'' = g - g_loc(y),  xi = A d/sqrt(|tan zeta - mu_s|),  g_loc = sqrt(p/(rho_p d^2)) (tan zeta - mu_s)/(b tan zeta),
g' = 0 at the bed and the surface (zero flux), p = rho g cos(zeta) (h - y), and u' = gamma_dot = tan(zeta) g;
|.| and (.)+ smoothed over the schema's yield_smoothing as the law smooths them (the same problem, not an approximation of it)."""
import math
from pathlib import Path

import numpy as np
import pytest

from granflow.schema import RHEOLOGY

from chute import D, JOP, NU, RHO, chute_weight, relative_error, solve_chute

A = 0.48
ROOT = Path(__file__).resolve().parents[1]
DELTA = RHEOLOGY["yield_smoothing"].default


def reference(zeta, h, slip_ratio, nodes=4001):
    """(ys, u, g) of the 1D problem by second-order finite differences (ghost-node Neumann ends)."""
    mu = math.tan(zeta)
    excess = mu - JOP["mu_s"]
    b = (JOP["mu_2"] - JOP["mu_s"]) / JOP["I_0"]
    xi2 = (A * D) ** 2 / math.sqrt(excess ** 2 + DELTA ** 2)
    ys = np.linspace(0.0, h, nodes)
    dy = ys[1] - ys[0]
    over = 0.5 * (excess + math.sqrt(excess ** 2 + DELTA ** 2))     # the law's smooth (.)+
    g_loc = np.sqrt(chute_weight(zeta) * (h - ys) / (RHO / NU)) / D * over / (b * mu)
    main = np.full(nodes, 1 + 2 * xi2 / dy ** 2)
    off = np.full(nodes - 1, -xi2 / dy ** 2)
    M = np.diag(main) + np.diag(off, 1) + np.diag(off, -1)
    M[0, 1] *= 2                        # g'(0) = 0: ghost g_{-1} = g_1
    M[-1, -2] *= 2                      # g'(h) = 0
    g = np.linalg.solve(M, g_loc)
    shear = mu * g
    u = slip_ratio * D * shear[0] + np.concatenate([[0.0], np.cumsum(0.5 * (shear[1:] + shear[:-1]) * dy)])
    return ys, u, g, g_loc


@pytest.mark.parametrize("mass, meshes", [("consistent", (8, 16, 32)), ("lumped", (16, 32, 64))])
def test_nonlocal_chute_converges_to_the_1d_solution(mass, meshes):
    """With the consistent mass order 2 in L2 expected: g is P1 and the strain rate is mu g; more than 1.7
    required (set before measuring; measured 2.29, 2.11; on finer meshes the error meets the finite-difference
    reference's own, ~1e-6). Mass-lumped (the default), the reaction is a vertex (trapezoid) rule, and
    g_loc ~ sqrt(h - y) at the free surface: the rule's error on that endpoint singularity is O(h^1.5), so the
    orders must rise towards 1.5 and the finest be within 0.1 of it (measured 1.41, 1.455; 1.486 on 128):
    the consistent mass's 2 fails it.
    The nonlocal profile differs from the local law's (g = g_loc) by more than ten times the finest error:
    the cooperativity length xi = 3.1 mm against h = 10 mm is what is tested."""
    zeta, h, slip = math.radians(22.0), 0.01, 2.0
    ys, u, g, g_loc = reference(zeta, h, slip)
    rheology = dict(law="nonlocal_fluidity", eta_min=0.0, eta_max=1e8, nonlocal_amplitude=A, fluidity_mass=mass,
                    **JOP)
    errors = []
    for n in meshes:
        model = solve_chute(n, zeta, h, slip, rheology, ys, u, fluidity=(ys, g))
        errors.append(relative_error(model, ys, u))
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(2)]
    shear_local = math.tan(zeta) * g_loc
    u_local = slip * D * shear_local[0] + np.concatenate(
        [[0.0], np.cumsum(0.5 * (shear_local[1:] + shear_local[:-1]) * np.diff(ys))])
    departure = float(np.sqrt(np.mean((u - u_local) ** 2) / np.mean(u ** 2)))
    print(f"nonlocal chute ({mass}): L2 errors {['%.2e' % e for e in errors]}, orders "
          f"{['%.2f' % o for o in orders]}, nonlocal vs local profile {departure:.3f}, g(h)/g(0) {g[-1] / g[0]:.3f}")
    if mass == "consistent":
        assert orders[-1] > 1.7, orders
    else:
        assert orders[0] < orders[1] and abs(orders[1] - 1.5) < 0.1, orders
    assert departure > 10 * errors[-1]


@pytest.mark.slow
def test_lumped_reaction_keeps_the_fluidity_positive_in_the_adc(tmp_path):
    """The exact g is >= 0 (g_loc >= 0, zero-flux boundaries). In the ADC's interface band xi << h; with F1's
    reaction mass-lumped (the P1 Laplacian an M-matrix on this Delaunay mesh) the discrete g is >= 0 too
    (set before measuring: -1e-9 of its maximum) and the run goes on; with the consistent mass the same
    start undershoots (it reached -0.45 at 0.031 s and failed at 0.035 s): the test sees the difference."""
    from granflow.case import load_case
    from granflow.postprocess.fields import FieldSeries
    from granflow.simulation import Run

    mins = {}
    for mass in ("lumped", "consistent"):
        case = load_case(ROOT / "cases" / "adc.yaml", ["physics.rheology.law=nonlocal_fluidity",
                                                       f"physics.rheology.fluidity_mass={mass}",
                                                       "time.end_time=0.03", "output.interval=0.03"])
        Run(case, tmp_path / mass, quiet=True).execute()
        series = FieldSeries(tmp_path / mass)
        g = series.at(len(series.times) - 1)["fluidity"]
        mins[mass] = g.min() / g.max()
    print(f"ADC at 0.03 s: min g / max g lumped {mins['lumped']:.2e}, consistent {mins['consistent']:.2e}")
    assert mins["lumped"] >= -1e-9
    assert mins["consistent"] < -1e-3
