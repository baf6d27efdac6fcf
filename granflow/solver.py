"""One PETSc SNES over the active blocks: Newton with line search, a MUMPS LU every iteration by default
or GMRES on the step's last LU factors (solver.reuse_factorisation), every PETSc option overridable from
the case (solver.petsc_options)."""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from . import block_preconditioner, fenicsx
from .block_preconditioner import BlockPreconditioner

DEFAULT_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "l2",   # coarse drum through the yield: 0 rejected steps (bt: 8), half the time
    "snes_stol": 0.0,
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
    "mat_mumps_icntl_14": 200,      # MUMPS workspace headroom (%): fill-in grows once the bed flows
    "mat_mumps_icntl_24": 1,        # detect null pivots instead of failing
}

REASONS = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int)}


def _set_lag_preconditioner(snes, lag: int) -> None:
    """SNESSetLagPreconditioner: SNES sets the PC's reuse flag from it after each Jacobian evaluation
    (-2: refactor this once, -1: keep the factors)."""
    f = fenicsx.petsc_function("SNESSetLagPreconditioner")
    if f is None:
        raise RuntimeError("solver.reuse_factorisation: SNESSetLagPreconditioner not found in the PETSc library")
    int_type = ctypes.c_int64 if np.dtype(PETSc.IntType).itemsize == 8 else ctypes.c_int32
    f.argtypes = [ctypes.c_void_p, int_type]
    if f(ctypes.c_void_p(snes.handle), int_type(lag)) != 0:
        raise RuntimeError(f"SNESSetLagPreconditioner({lag}) failed")


class JacobianMatrix:
    """The Jacobian's PETSc matrix and its assembly. In serial, dolfinx assembles into its own CSR matrix,
    whose arrays the PETSc matrix MUMPS factorises shares (MatCreateSeqAIJWithArrays, no copy): the same
    values in the same order of summation, in less time than inserting cell by cell through PETSc's
    MatSetValuesLocal (a third less on the default drum's Jacobian, `results/element_cost.csv`). Under MPI,
    PETSc's own distributed matrix (`shared_csr` false: that in serial too, as benchmarks/element_cost.py
    compares them)."""

    def __init__(self, a, bcs, comm, shared_csr: Optional[bool] = None):
        self.a, self.bcs = a, bcs
        shared = comm.size == 1 if shared_csr is None else shared_csr
        if shared and comm.size > 1:
            raise ValueError("JacobianMatrix: the shared CSR arrays hold one rank's rows only (serial)")
        self.csr = fenicsx.SharedCSR(a, comm) if shared else None
        self.mat = fenicsx.create_matrix(a) if self.csr is None else self.csr.mat

    def assemble(self) -> None:
        if self.csr is None:
            self.mat.zeroEntries()
            fenicsx.assemble_matrix(self.mat, self.a, self.bcs)
        else:
            self.csr.zero()
            self.csr.assemble(self.bcs)
        self.mat.assemble()     # also marks the values as changed, so the next LU refactorises


# MUMPS's INFOG(1) error codes a run meets (MUMPS 5 users' guide, "Error diagnostics"), and what to do
RAISE_ICNTL_14 = "raise solver.petsc_options.mat_mumps_icntl_14"
MUMPS_ERRORS = {-8: f"its integer workspace too small: {RAISE_ICNTL_14}",
                -9: f"its workspace too small: {RAISE_ICNTL_14}",
                -10: "the matrix is numerically singular",
                -13: "a memory allocation failed: the machine is out of memory",
                -14: f"its integer workspace too small: {RAISE_ICNTL_14}",
                -15: f"its integer workspace too small: {RAISE_ICNTL_14}",
                -19: "solver.petsc_options.mat_mumps_icntl_23 (its memory per process, MB) is too small",
                -20: f"its reception buffer too small: {RAISE_ICNTL_14}",
                -38: "a parallel ordering (mat_mumps_icntl_28 2) needs PT-SCOTCH or ParMETIS, which this MUMPS "
                     "was built without: remove solver.petsc_options.mat_mumps_icntl_28 / _29"}

# every error but a singular matrix is a setting or the machine's memory, the same for any step size
STEP_INDEPENDENT_ERRORS = frozenset(MUMPS_ERRORS) - {-10}


@dataclass
class SolveResult:
    converged: bool
    iterations: int
    reason: int
    residual: float
    factor_error: Optional[int] = None       # MUMPS's INFOG(1) where its factorisation failed

    @property
    def snes_reason(self) -> str:
        return REASONS.get(self.reason, str(self.reason))

    @property
    def reason_name(self) -> str:
        """SNES's reason, with MUMPS's where the factorisation failed (a failure message)."""
        name = self.snes_reason
        if self.factor_error is None:
            return name
        why = MUMPS_ERRORS.get(self.factor_error, "see MUMPS's error diagnostics")
        return f"{name}, the LU factorisation failed (MUMPS INFOG(1) = {self.factor_error}: {why})"

    @property
    def step_independent(self) -> bool:
        """The solve failed for a reason a smaller step cannot mend (MUMPS out of its memory or settings)."""
        return self.factor_error in STEP_INDEPENDENT_ERRORS


class NonlinearSolver:
    """F(w) = 0 for the model's state w, starting from the values w holds."""

    _count = 0

    def __init__(self, model, case, options: Optional[Dict[str, object]] = None):
        self.model = model
        self.w = model.w
        self.L = fem.form(model.F)
        self.a = fem.form(model.J)
        self.bcs = model.bcs
        self.b = fenicsx.create_vector(self.L)
        self.jacobian = JacobianMatrix(self.a, self.bcs, model.mesh.comm)
        self.x = fenicsx.petsc_vec(self.w).copy()
        comm = model.mesh.comm
        self.snes = PETSc.SNES().create(comm)
        NonlinearSolver._count += 1
        prefix = f"granflow{NonlinearSolver._count}_"
        self.snes.setOptionsPrefix(prefix)
        opts = PETSc.Options()
        merged = dict(DEFAULT_OPTIONS)
        merged.update({"snes_atol": case.solver.atol, "snes_rtol": case.solver.rtol,
                       "snes_max_it": case.solver.max_iterations})
        krylov = case.solver.linear_solver == "fieldsplit"
        # reuse_factorisation is the direct path's: the Krylov path has no LU to keep
        self.reuse = case.solver.reuse_factorisation and not krylov
        if self.reuse:          # Newton-Krylov on the last LU (refactored by _jacobian when GMRES slows)
            merged.update({"ksp_type": "gmres", "ksp_rtol": case.solver.krylov_rtol, "ksp_atol": 0.0,
                           "ksp_max_it": case.solver.krylov_max_iterations,
                           "ksp_gmres_restart": case.solver.krylov_max_iterations,
                           "snes_max_linear_solve_fail": case.solver.max_iterations + 1})
        if krylov:              # FGMRES with the fields' block preconditioner (block_preconditioner.py)
            merged.update(block_preconditioner.options(model, case))
        self.direct = not krylov
        self.refactor_iterations = case.solver.refactor_iterations
        self._refactor = True
        self.factorisations = 0
        self.linear_iterations = 0
        merged.update(case.solver.petsc_options)
        merged.update(options or {})
        for key, value in merged.items():
            opts[prefix + key] = value
        self._option_keys = [prefix + key for key in merged]
        self._user_options = {prefix + str(key): str(key) for key in case.solver.petsc_options}
        self.snes.setFunction(self._residual, self.b)
        self.snes.setJacobian(self._jacobian, self.jacobian.mat)
        self.snes.setFromOptions()
        # Convergence on the RMS residual density: the 2-norm over sqrt(N) divided by the mean cell
        # measure. Each block's residual is already dimensionless (divided by its load scale), so `atol`
        # is the same fraction of the load for every block and on every mesh.
        area = comm.allreduce(fem.assemble_scalar(fem.form(1.0 * ufl.dx(domain=model.mesh))), op=MPI.SUM)
        cells = comm.allreduce(model.mesh.topology.index_map(model.mesh.topology.dim).size_local, op=MPI.SUM)
        n = self.b.getSize()
        self.norm_scale = np.sqrt(n) * area / cells
        self.atol, self.rtol = float(merged["snes_atol"]), float(merged["snes_rtol"])
        self.max_it = int(merged["snes_max_it"])
        self.divergence_tolerance = case.solver.divergence_tolerance
        self.min_it = case.solver.min_iterations
        self.update_tol = case.solver.update_tolerance
        field_scale = model.field_scales()
        # per field: its owned dofs in the local array, and its scale (update criterion, hot spot)
        self._field_blocks = [(model.owned_dofs(f), field_scale[f]) for f in model.fields]
        self.snes.setConvergenceTest(self._converged)
        self.snes.getKSP().setFromOptions()
        self.blocks = BlockPreconditioner(model, self.snes.getKSP(), self.jacobian.mat) \
            if krylov and block_preconditioner.has_flow(model) else None
        self.options = merged
        self.divergence_test = True            # off: only max_iterations ends a non-converging Newton
        self._prefix = prefix

    def set_careful(self, on: bool) -> None:
        """The last resort for a step that failed at dt_min: Newton damped by the l2 line search (the default,
        for a case that takes the full step) and run without the divergence test; off: the case's own. (This
        petsc4py has no SNES.getLineSearch: the type goes through the options database, re-read.)"""
        self.divergence_test = not on
        key = "snes_linesearch_type"
        if self.options[key] != DEFAULT_OPTIONS[key]:
            PETSc.Options()[self._prefix + key] = DEFAULT_OPTIONS[key] if on else self.options[key]
            self.snes.setFromOptions()

    def unused_user_options(self):
        """The case's solver.petsc_options that PETSc has not read (a misspelled or inapplicable option has
        no effect and PETSc says nothing): ask after a solve, when every object has read its options."""
        used = fenicsx.petsc_function("PetscOptionsUsed")
        if used is None:
            return []
        flag = ctypes.c_int(0)
        unused = []
        for full, key in self._user_options.items():
            if used(None, full.encode(), ctypes.byref(flag)) == 0 and not flag.value:
                unused.append(key)
        return unused

    def close(self) -> None:
        """Remove this solver's entries from PETSc's options database (it holds at most 512 options; a
        process that builds many solvers, a sweep or a benchmark, filled it) and free the SNES."""
        opts = PETSc.Options()
        for key in self._option_keys:
            opts.delValue(key)
        self._option_keys = []
        if self.blocks is not None:
            self.blocks.close()
        self.snes.destroy()

    def _converged(self, snes, it, norms):
        _, _, fnorm = norms
        reason = PETSc.SNES.ConvergedReason
        if it == 0:
            self.f0 = fnorm
        else:
            self._after_linear_solve(snes.getKSP())
        if not np.isfinite(fnorm):
            return reason.DIVERGED_FNORM_NAN
        if self.divergence_test and it > 0 \
                and fnorm > self.divergence_tolerance * max(self.f0, self.atol * self.norm_scale):
            return reason.DIVERGED_DTOL        # PETSc's divtol test, which this test replaces
        if it < self.min_it:
            return reason.CONVERGED_ITERATING
        if fnorm / self.norm_scale < self.atol:
            return reason.CONVERGED_FNORM_ABS
        if it > 0 and fnorm < self.rtol * self.f0:
            return reason.CONVERGED_FNORM_RELATIVE
        if it > 0 and self._update_negligible(snes):
            return reason.CONVERGED_SNORM_RELATIVE
        if it >= self.max_it:
            return reason.DIVERGED_MAX_IT
        return reason.CONVERGED_ITERATING

    def linear_counts(self) -> Dict[str, int]:
        """LU factorisations and Krylov iterations so far (summary.json)."""
        return {"lu_factorisations": self.factorisations, "krylov_iterations": self.linear_iterations}

    def _after_linear_solve(self, ksp) -> None:
        """Count the linear solve's Krylov iterations; with reuse_factorisation, ask for a new LU at the next
        Jacobian when GMRES needed more than refactor_iterations or did not converge."""
        n = ksp.getIterationNumber()
        self.linear_iterations += n
        if n > self.refactor_iterations or ksp.getConvergedReason() < 0:
            self._refactor = True

    def _update_negligible(self, snes) -> bool:
        """The last Newton update is below update_tolerance times each field's scale (MPI max)."""
        dx = snes.getSolutionUpdate().array_r
        worst = 0.0
        for dofs, scale in self._field_blocks:
            if dofs.size:
                worst = max(worst, float(np.max(np.abs(dx[dofs]))) / scale)
        return self.model.mesh.comm.allreduce(worst, op=MPI.MAX) < self.update_tol

    def residual_density(self) -> float:
        """RMS residual density of the last solve (the quantity `atol` bounds)."""
        return self.snes.getFunctionNorm() / self.norm_scale

    def _update(self, x):
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        w = fenicsx.petsc_vec(self.w)
        x.copy(w)
        w.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        self.model.at_iterate()

    def _residual(self, snes, x, b):
        self._update(x)
        with b.localForm() as bl:
            bl.set(0.0)
        fenicsx.assemble_vector(b, self.L)
        fenicsx.apply_lifting(b, self.a, self.bcs, x, alpha=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fenicsx.set_bc(b, self.bcs, x, alpha=-1.0)

    def _jacobian(self, snes, x, A, P):
        # SNES evaluates the residual at x first: w (and its iterate copy) already hold x
        self.jacobian.assemble()
        if self.blocks is not None:             # its Schur complement's preconditioner from this Jacobian
            self.blocks.update()
            return
        refactor = self._refactor or not self.reuse
        if self.reuse:          # read by SNES right after this callback returns
            _set_lag_preconditioner(snes, -2 if refactor else -1)
        self.factorisations += refactor and self.direct
        self._refactor = False

    def solve(self) -> SolveResult:
        # a step's first Newton iteration factorises (reuse_factorisation keeps factors within a step only):
        # a step's solve then depends on its start alone, so a resumed run repeats the uninterrupted one
        self._refactor = True
        fenicsx.petsc_vec(self.w).copy(self.x)
        try:
            self.snes.solve(None, self.x)
        except PETSc.Error:
            return SolveResult(False, self.snes.getIterationNumber(), -99, float("nan"), self._after_failure())
        reason = self.snes.getConvergedReason()
        its = self.snes.getIterationNumber()
        fnorm = self.snes.getFunctionNorm()
        self._update(self.x)
        finite = bool(np.isfinite(self.x.norm()))
        failed = reason <= 0 or not finite
        return SolveResult(not failed, its, reason, fnorm, self._after_failure() if failed else None)

    def _after_failure(self) -> Optional[int]:
        """After a failed solve: MUMPS's INFOG(1) where it is an error (negative; the same on every rank;
        None when the factorisation did not fail, or the LU is not MUMPS's), read before the factors are
        dropped (_reset_factorisation)."""
        try:
            info = self.snes.getKSP().getPC().getFactorMatrix().getMumpsInfog(1)
        except (PETSc.Error, AttributeError):
            info = 0
        self._reset_factorisation()
        return int(info) if info < 0 else None

    def _reset_factorisation(self) -> None:
        """Drop the LU factors after a failure: PETSc keeps a failed factorisation's error flag, and
        every retry (at any dt) then failed at once with DIVERGED_LINEAR_SOLVE after 0 iterations."""
        self.snes.getKSP().getPC().reset()
        self.snes.getKSP().setFromOptions()

    def residual_hotspot(self) -> Dict[str, object]:
        """Field and position of the largest residual entry at the current state (for failure messages)."""
        self._residual(self.snes, fenicsx.petsc_vec(self.w), self.b)
        values = self.b.array
        model = self.model
        best = {"field": None, "value": 0.0, "x": None}
        for f, (owned, _) in zip(model.fields, self._field_blocks):
            dofs = model.dofs(f)
            if owned.size == 0:
                continue
            k = int(np.argmax(np.abs(values[owned])))
            if abs(values[owned[k]]) >= abs(best["value"]):
                V = model.space(f)
                coords = V.tabulate_dof_coordinates()
                bs = V.dofmap.index_map_bs
                local_index = int(np.where(dofs == owned[k])[0][0]) // bs
                best = {"field": f, "value": float(values[owned[k]]),
                        "x": [float(c) for c in coords[local_index][:2]]}
        comm = model.mesh.comm
        everyone = comm.allgather(best)
        return max(everyone, key=lambda r: abs(r["value"]))
