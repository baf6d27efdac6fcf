"""Fines transport (S1, S2) on a column under imposed uniform shear: no flow solve, only omega.

Two shocks (flux S omega (1 - omega) along gravity): a lower one (pure fines below) rises at S omega0, an
upper one (pure coarse above) falls at S (1 - omega0); they meet at t = H/S at height omega0 H.
Steady profile with diffusion: omega = 1/(1 + C exp(Pe z/H)), Pe = S H/D."""
import math

import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI

from verification import ShearColumn, logistic_constant

H, S = ShearColumn.H, ShearColumn.S


def test_two_shocks(tmp_path):
    omega0, t_end = 0.3, 0.5 * H / S
    rows = []
    for ny in (25, 50, 100, 200):
        h = H / ny
        col = ShearColumn(ny, omega0, diffusivity=S * h, t_end=t_end, dt=0.5 * h / S, run_dir=tmp_path / f"c{ny}")
        assert col.run() == 0
        over, under = col.bounds_violation()
        rows.append({"ny": ny, "l1": col.two_shock_l1(), "mass": col.fines_mass_error(), "over": over,
                     "under": under})
    for r in rows:
        print(f"two shocks ny={r['ny']:4d} L1 {r['l1']:.3e} mass {r['mass']:.1e} "
              f"overshoot {r['over']:.1e} undershoot {r['under']:.1e}")
    orders = [math.log(rows[i]["l1"] / rows[i + 1]["l1"]) / math.log(2) for i in range(len(rows) - 1)]
    print("two shocks observed L1 orders", ["%.2f" % o for o in orders])
    # D = S h: each shock is a viscous shock of width ~ D/S = h, so the L1 error is O(h), order 1 (approached
    # from below while the shocks' widths are not yet small against their separation)
    assert abs(orders[-1] - 1.0) < 0.2, orders
    assert all(rows[i]["l1"] > rows[i + 1]["l1"] for i in range(len(rows) - 1))
    assert all(r["mass"] < 1e-10 for r in rows)
    assert rows[-1]["over"] < 1e-3 and rows[-1]["under"] < 1e-3


def logistic_error(col, pe, C):
    """Run the column to its steady state: the relative L2 error of omega against 1/(1 + C exp(Pe z/H));
    the fines mass conserved to 1e-10 on the way."""
    assert col.run() == 0
    x = ufl.SpatialCoordinate(col.model.mesh)
    exact = 1 / (1 + C * ufl.exp(pe * x[1] / H))
    dxq = ufl.dx(metadata={"quadrature_degree": 8})

    def integral(e):
        return MPI.COMM_WORLD.allreduce(fem.assemble_scalar(fem.form(e * dxq)), op=MPI.SUM)

    assert col.fines_mass_error() < 1e-10
    return math.sqrt(integral((col.omega() - exact) ** 2) / integral(exact ** 2))


@pytest.mark.parametrize("pe", [5.0, 20.0])
def test_steady_profile_with_diffusion(tmp_path, pe):
    omega0 = 0.3
    diffusivity = S * H / pe
    C = logistic_constant(pe, omega0)
    errors = []
    for ny in (20, 40, 80):
        col = ShearColumn(ny, omega0, diffusivity, t_end=40 * max(H * H / diffusivity, H / S),
                          dt=0.1 * H / S / ny, run_dir=tmp_path / f"c{ny}", fixed_dt=False)
        errors.append(logistic_error(col, pe, C))
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(len(errors) - 1)]
    print(f"steady Pe={pe:g}: L2 errors {['%.2e' % e for e in errors]}, orders {['%.2f' % o for o in orders]}")
    assert all(o >= 1.5 for o in orders)


def test_supg_steady_profile_at_high_peclet(tmp_path):
    """stabilisation supg at Pe = 100 (cell Peclet numbers S h/2D of 1, 0.5 and 0.25 on 50, 100, 200 cells):
    the consistent stabilisation converges to the logistic at second order once the profile is resolved
    (the residual leaves out only P1's vanishing second-order terms: an O(h^2) inconsistency there). On 25
    cells (cell Peclet 2) SUPG's steady profile under- and overshoots past the admissibility bound at
    steps above ~0.3 s, and the run crawls (76,000 steps to its end; measured)."""
    omega0, pe = 0.3, 100.0
    diffusivity = S * H / pe
    C = logistic_constant(pe, omega0)
    errors = []
    for ny in (50, 100, 200):
        col = ShearColumn(ny, omega0, diffusivity, t_end=40 * max(H * H / diffusivity, H / S),
                          dt=0.1 * H / S / ny, run_dir=tmp_path / f"c{ny}", fixed_dt=False, stabilisation="supg")
        errors.append(logistic_error(col, pe, C))
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(len(errors) - 1)]
    print(f"supg steady Pe={pe:g}: L2 errors {['%.2e' % e for e in errors]}, orders {['%.2f' % o for o in orders]}")
    assert all(o >= 1.5 for o in orders)


def test_supg_two_shocks_with_half_the_diffusion(tmp_path):
    """stabilisation supg on the two-shock problem with D = S h/2, half the diffusion the Galerkin test
    needs: bounded, the fines conserved, L1 error O(h) (viscous shocks of width ~ h)."""
    omega0, t_end = 0.3, 0.5 * H / S
    rows = []
    for ny in (25, 50, 100, 200):
        h = H / ny
        col = ShearColumn(ny, omega0, diffusivity=0.5 * S * h, t_end=t_end, dt=0.5 * h / S,
                          run_dir=tmp_path / f"c{ny}", stabilisation="supg")
        assert col.run() == 0
        over, under = col.bounds_violation()
        rows.append((col.two_shock_l1(), col.fines_mass_error(), over, under))
    orders = [math.log(rows[i][0] / rows[i + 1][0]) / math.log(2) for i in range(len(rows) - 1)]
    print("supg two shocks: L1", ["%.2e" % r[0] for r in rows], "orders", ["%.2f" % o for o in orders],
          "over/under", [("%.0e" % r[2], "%.0e" % r[3]) for r in rows])
    assert abs(orders[-1] - 1.0) < 0.2, orders
    assert all(r[1] < 1e-10 and r[2] < 1e-3 and r[3] < 1e-3 for r in rows)


def test_shock_capturing_bounds_underresolved_shocks(tmp_path):
    """stabilisation supg with shock_capturing (S1dc) on the two-shock problem with D = S h/16, far below what
    the mesh resolves: without it SUPG over/undershoots past the admissibility bound and the run fails on
    100 cells; with c_dc = 1 it runs on 25, 50 and 100 cells, the fines conserved, the L1 error falling with
    h (the shocks are as wide as the capturing makes them, ~h: no order is claimed), and within 2x of the
    error of SUPG alone where that is bounded (D = S h/2, 200 cells), as is the capturing's own error there."""
    omega0, t_end = 0.3, 0.5 * H / S

    def column(ny, c_dc):
        h = H / ny
        return ShearColumn(ny, omega0, diffusivity=S * h / 16, t_end=t_end, dt=0.5 * h / S, fixed_dt=False,
                           run_dir=tmp_path / f"c{ny}_{c_dc}", stabilisation="supg", shock_capturing=c_dc)

    assert column(100, 0.0).run() != 0
    errors = []
    for ny in (25, 50, 100):
        col = column(ny, 1.0)
        assert col.run() == 0
        errors.append(col.two_shock_l1())
        assert col.fines_mass_error() < 1e-10
    print("supg + shock capturing, D = S h/16: L1", ["%.2e" % e for e in errors])
    assert errors[0] > errors[1] > errors[2]
    # where SUPG alone is bounded (D = S h/2, 200 cells), without and with the capturing
    resolved = []
    for c_dc in (0.0, 1.0):
        h = H / 200
        col = ShearColumn(200, omega0, diffusivity=0.5 * S * h, t_end=t_end, dt=0.5 * h / S, fixed_dt=False,
                          run_dir=tmp_path / f"resolved_{c_dc}", stabilisation="supg", shock_capturing=c_dc)
        assert col.run() == 0
        resolved.append(col.two_shock_l1())
    print("D = S h/2, 200 cells: L1 without / with shock capturing", ["%.2e" % e for e in resolved])
    # its price where SUPG alone is bounded, and the under-resolved error against the resolved one: each
    # within 2x (measured 1.84x and 1.56x; docs/model.md S1dc quotes them)
    assert resolved[1] < 2.0 * resolved[0]
    assert errors[2] < 2.0 * resolved[0]


def test_rotated_gravity_settles_fines_towards_new_down(tmp_path):
    """Gravity turned by 90 degrees (pointing to -x): the fines move to the x = 0 side of a closed box."""
    col = ShearColumn(20, 0.3, diffusivity=S * H / 40, t_end=0.2 * H / S, dt=0.25 * H / 20 / S,
                      run_dir=tmp_path / "box", gravity=[-9.81, 0.0], width=H, nx=20)
    assert col.run() == 0
    model, omega = col.model, col.omega()
    x = ufl.SpatialCoordinate(model.mesh)
    mean_x = model.integral(omega * x[0]) / model.integral(omega)
    mean_y = model.integral(omega * x[1]) / model.integral(omega)
    print(f"rotated gravity: fines centroid ({mean_x / H:.3f}, {mean_y / H:.3f}) H, from (0.5, 0.5) H")
    assert mean_x < 0.45 * H                                # fines shifted towards x = 0 (the new down)
    assert abs(mean_y - 0.5 * H) < 1e-6 * H                 # and not along the old gravity
    assert col.fines_mass_error() < 1e-10


def test_many_runs_in_one_process(tmp_path):
    """Each solver removes its PETSc options when its run ends: the options database holds at most 512
    entries, and a sweep or benchmark building many solvers used to overflow it."""
    for i in range(50):
        col = ShearColumn(4, 0.3, 1e-4, t_end=0.01, dt=0.005, run_dir=tmp_path / f"r{i}")
        assert col.run() == 0


@pytest.mark.parametrize("gamma_dot", [10.0, 40.0])
def test_schlick_law_with_shear_diffusion_steady_logistic(tmp_path, gamma_dot):
    """schlick_2015 percolation (S = C_S d_f ln(d_c/d_f)) against the physical diffusion C_D gamma_dot d^2
    (S3) alone: the steady profile is the logistic omega = 1/(1 + C exp(z/l)), l = C_D d^2/S, whatever the
    shear rate (both scale with it). C_D is chosen for Pe = H/l = 10 (the literature's 0.042 gives Pe ~ 190
    on this column, a front one cell thick on these meshes); the paper's C_S is kept."""
    import numpy as np

    omega0, d, C_S = 0.3, 1.5e-3, 0.26
    S_len = C_S * ShearColumn.D_F * np.log(ShearColumn.D_C / ShearColumn.D_F)       # S = v_s / gamma_dot, m
    pe = 10.0
    C_D = S_len * H / pe / d ** 2
    C = logistic_constant(pe, omega0)
    v = S_len * gamma_dot
    errors = []
    for ny in (20, 40, 80):
        col = ShearColumn(ny, omega0, 0.0, t_end=40 * H / v, dt=0.1 * H / v / ny, run_dir=tmp_path / f"c{ny}",
                          fixed_dt=False, percolation={"law": "schlick_2015", "C_S": C_S},
                          shear_diffusion=C_D, gamma_dot=gamma_dot, diameter=d)
        errors.append(logistic_error(col, pe, C))
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(len(errors) - 1)]
    print(f"schlick_2015 + shear diffusion, gamma_dot {gamma_dot:g}: L2 errors {['%.2e' % e for e in errors]}, "
          f"orders {['%.2f' % o for o in orders]}")
    assert all(o >= 1.5 for o in orders)


def test_trewhela_law_steady_profile_under_pressure(tmp_path):
    """trewhela_2021 against the diffusion C_D gamma_dot d^2 in a column under a lithostatic pressure with
    a surcharge, p = p_0 + rho_g g (H - z) (p_0 = rho_g g H): the pressure halves the segregation velocity
    from top to bottom, so the steady profile is not a logistic. Reference: zero net flux,
    omega' = -q(z, omega) omega (1 - omega) / D, integrated by scipy (rtol 1e-11) and shot on omega(0) for
    the mean omega_0; q with the same smooth p+ = (p + sqrt(p^2 + p_s^2))/2, p_s = rho_g g d, as the model.
    C_D is chosen for an integrated Peclet number of 10 at omega_0 (Trewhela et al.'s A = 0.108 gives ~700
    here: a front one cell thick); the paper's B, C, E are kept. P1 fines: L2 order 2 expected, >= 1.5
    asserted like the other steady columns."""
    import numpy as np
    from scipy.integrate import quad, solve_ivp
    from scipy.optimize import brentq

    from granflow.schema import MATERIAL, PERCOLATION

    omega0, d, gamma_dot, g = 0.3, 1.5e-3, 10.0, 9.81
    B, Cc, E = (PERCOLATION[k].default for k in ("B", "C", "E"))
    rho_g = MATERIAL["density"].default
    rho_s = rho_g / MATERIAL["solid_fraction"].default
    df, dc = ShearColumn.D_F, ShearColumn.D_C
    R = dc / df
    p0, p_s = rho_g * g * H, rho_g * g * d

    def p_plus(z):
        p = p0 + rho_g * g * (H - z)
        return 0.5 * (p + math.sqrt(p * p + p_s * p_s))

    def q_over_shear(z, w):          # q / |gamma_dot|, m
        dbar = w * df + (1 - w) * dc
        return ((R - 1) + E * (1 - w) * (R - 1) ** 2) * B * rho_s * g * dbar ** 2 / (Cc * rho_s * g * dbar + p_plus(z))

    pe = 10.0
    C_D = quad(lambda z: q_over_shear(z, omega0), 0, H)[0] / pe / d ** 2

    def profile(w_bottom):
        rhs = lambda z, w: [-q_over_shear(z, w[0]) * w[0] * (1 - w[0]) / (C_D * d ** 2)]
        return solve_ivp(rhs, (0, H), [w_bottom], rtol=1e-11, atol=1e-13, dense_output=True)

    def mean_excess(w_bottom):
        sol = profile(w_bottom)
        return quad(lambda z: sol.sol(z)[0], 0, H, limit=200)[0] / H - omega0

    reference = profile(brentq(mean_excess, omega0, 1 - 1e-9, xtol=1e-14)).sol
    v = q_over_shear(H, omega0) * gamma_dot
    errors = []
    for ny in (20, 40, 80):
        col = ShearColumn(ny, omega0, 0.0, t_end=40 * H / v, dt=0.1 * H / v / ny, run_dir=tmp_path / f"c{ny}",
                          fixed_dt=False, percolation={"law": "trewhela_2021"}, shear_diffusion=C_D,
                          gamma_dot=gamma_dot, diameter=d,
                          pressure=lambda x: p0 + rho_g * g * (H - x[1]))
        assert col.run() == 0
        assert col.fines_mass_error() < 1e-10
        V = col.omega().function_space
        exact = fem.Function(V)
        exact.interpolate(lambda x: reference(x[1])[0])
        # the relative discrete l2 norm of the nodal error
        e = col.omega().x.array - exact.x.array
        errors.append(float(np.sqrt(MPI.COMM_WORLD.allreduce(np.sum(e * e), op=MPI.SUM)
                                    / MPI.COMM_WORLD.allreduce(np.sum(exact.x.array ** 2), op=MPI.SUM))))
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(len(errors) - 1)]
    print(f"trewhela_2021 under pressure: nodal errors {['%.2e' % e for e in errors]}, "
          f"orders {['%.2f' % o for o in orders]}")
    assert all(o >= 1.5 for o in orders)
