"""The Krylov path of the Newton solve (`solver.linear_solver: fieldsplit`): FGMRES on the whole Newton
system, preconditioned by its blocks made explicit to PETSc as index sets per field.

- the flow block (u, p) by a Schur-complement factorisation: the velocity block by ILU (algebraic
  multigrid, hypre's BoomerAMG, by a PETSc option: measured worse on the drum, below), the Schur complement by
      S_p = A_pp - (L/U) int (1/eta) p q w dV,
  A_pp the Jacobian's own pressure block (the equal-order stabilisation, the tumblers' air relief) and the
  pressure mass matrix weighted by the mixture's 1/eta, reassembled with every Jacobian: the viscosity
  contrast of a yielding bed in air (eta_a to eta_max, up to 1e8) is in it: "the widely used inverse
  viscosity-weighted pressure mass matrix approximation of the Schur complement" of Stokes flow with
  heterogeneous viscosity, against which Rudi, Stadler & Ghattas (arXiv:1607.03936, w-BFBT) measure theirs.
  (L/U) is the continuity residual's scale (physics/flow.py);
- each scalar field (theta, phi, fines, fluidity) by ILU of its own block (block Jacobi in parallel);
- the blocks in one Gauss-Seidel sweep, flow first (PETSc's multiplicative fieldsplit).
Each level is a PETSc options prefix (`fieldsplit_flow_...`, `fieldsplit_flow_fieldsplit_u_...`, ...) that a
case's solver.petsc_options can override.
"""
from __future__ import annotations

from typing import Dict, List

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from . import fenicsx

FLOW = ("u", "p")


def has_flow(model) -> bool:
    return all(f in model.fields for f in FLOW)


def options(model, case) -> Dict[str, object]:
    """The PETSc options of the Krylov path (under the solver's prefix). A model without the flow block
    (the split coupling's fines solve) is scalar fields alone: FGMRES on ILU of the whole system."""
    s = case.solver
    opts: Dict[str, object] = {
        "ksp_type": "fgmres", "ksp_rtol": s.fieldsplit_rtol, "ksp_atol": 0.0, "ksp_max_it": s.fieldsplit_max_iterations,
        "ksp_gmres_restart": s.fieldsplit_max_iterations, "ksp_gmres_modifiedgramschmidt": True,
        "snes_max_linear_solve_fail": s.max_iterations + 1}
    if not has_flow(model):
        opts.update({"pc_type": "bjacobi", "sub_pc_type": "ilu"})
        return opts
    opts.update({
        "pc_type": "fieldsplit", "pc_fieldsplit_type": "multiplicative",
        "fieldsplit_flow_ksp_type": "preonly", "fieldsplit_flow_pc_type": "fieldsplit",
        "fieldsplit_flow_pc_fieldsplit_type": "schur", "fieldsplit_flow_pc_fieldsplit_schur_fact_type": "full",
        "fieldsplit_flow_fieldsplit_u_ksp_type": "preonly",
        "fieldsplit_flow_fieldsplit_p_ksp_type": "preonly", "fieldsplit_flow_fieldsplit_p_pc_type": "bjacobi",
        "fieldsplit_flow_fieldsplit_p_sub_pc_type": "ilu",
    })
    # the velocity block by ILU (block Jacobi in parallel): on the drum's first 0.2 s it took 25 and 54 FGMRES
    # iterations a Newton step on 348 and 1328 cells, where one BoomerAMG V-cycle took 126 and 111 and GAMG
    # 173 (benchmarks/krylov.py); set fieldsplit_flow_fieldsplit_u_pc_type hypre for AMG
    opts.update({"fieldsplit_flow_fieldsplit_u_pc_type": "bjacobi", "fieldsplit_flow_fieldsplit_u_sub_pc_type": "ilu"})
    for field in scalar_fields(model):
        opts.update({f"fieldsplit_{field}_ksp_type": "preonly", f"fieldsplit_{field}_pc_type": "bjacobi",
                     f"fieldsplit_{field}_sub_pc_type": "ilu"})
    return opts


def scalar_fields(model) -> List[str]:
    return [f for f in model.fields if f not in FLOW]


def _blocked(dofs: np.ndarray, size: int) -> bool:
    """The sorted dofs come in runs of `size` consecutive indices: each node's components side by side in
    the mixed numbering."""
    return dofs.size % size == 0 and bool(np.all(dofs.reshape(-1, size) - dofs.reshape(-1, size)[:, :1]
                                               == np.arange(size)))


def _global_is(comm, owned_local: np.ndarray, start: int) -> PETSc.IS:
    return PETSc.IS().createGeneral(np.asarray(owned_local + start, dtype=PETSc.IntType), comm=comm)


class BlockPreconditioner:
    """For a model with the flow block (has_flow), sets the fieldsplit of a NonlinearSolver's KSP: the splits' index sets at construction, the flow
    block's inner Schur split and its S_p at the first Jacobian, S_p again at every Jacobian."""

    def __init__(self, model, ksp: PETSc.KSP, J: PETSc.Mat):
        self.model, self.ksp, self.J = model, ksp, J
        comm = model.mesh.comm
        imap, bs = model.W.dofmap.index_map, model.W.dofmap.index_map_bs
        start = imap.local_range[0] * bs
        owned = {f: np.sort(model.owned_dofs(f)) for f in model.fields}
        flow_local = np.sort(np.concatenate([owned["u"], owned["p"]]))
        self.is_flow = _global_is(comm, flow_local, start)
        self.is_p = _global_is(comm, owned["p"], start)
        splits = [("flow", self.is_flow)] + [(f, _global_is(comm, owned[f], start)) for f in scalar_fields(model)]
        pc = ksp.getPC()
        pc.setType("fieldsplit")
        pc.setFieldSplitIS(*splits)
        # u and p inside the flow block: their positions in the flow block's global numbering
        offset = comm.exscan(flow_local.size) or 0
        position = {f: np.searchsorted(flow_local, owned[f]) + offset for f in FLOW}
        self.inner = [(f, PETSc.IS().createGeneral(position[f].astype(PETSc.IntType), comm=comm)) for f in FLOW]
        gdim = model.mesh.geometry.dim
        if _blocked(owned["u"], gdim):           # a node's velocity components side by side: AMG's block size
            self.inner[0][1].setBlockSize(gdim)
        self.mass = self._inverse_viscosity_mass()
        self.Sp = None
        self.flow_pc = None

    def _inverse_viscosity_mass(self):
        """-(L/U) int (1/eta) p q w dV on the mixed space (only its p-p block is nonzero): S_p's second part."""
        m, ctx = self.model, self.model.ctx
        trial, test = ufl.TrialFunction(m.W), ufl.TestFunction(m.W)
        p, q = ufl.split(trial)[m.index["p"]], ufl.split(test)[m.index["p"]]
        scale = ctx.scales.length / ctx.scales.velocity
        form = fem.form(-scale / m.mixture.eta * p * q * ctx.ops.weight * ctx.dx)
        return form, fenicsx.create_matrix(form)

    def update(self) -> None:
        """After the Jacobian's assembly: S_p from it, and on the first call the flow block's inner split."""
        form, M = self.mass
        M.zeroEntries()
        fenicsx.assemble_matrix(M, form, [])
        M.assemble()
        Sp = self.J.createSubMatrix(self.is_p, self.is_p)
        Sp.axpy(1.0, M.createSubMatrix(self.is_p, self.is_p), structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
        if self.Sp is not None:
            self.Sp.destroy()
        self.Sp = Sp
        if self.flow_pc is None:
            self.ksp.setOperators(self.J, self.J)
            self.ksp.getPC().setUp()
            flow_ksp = self.ksp.getPC().getFieldSplitSubKSP()[0]
            self.flow_pc = flow_ksp.getPC()
            self.flow_pc.setFieldSplitIS(*self.inner)
        self.flow_pc.setFieldSplitSchurPreType(PETSc.PC.SchurPreType.USER, self.Sp)

    def close(self) -> None:
        for obj in (self.Sp, self.mass[1], self.is_flow, self.is_p, *(i for _, i in self.inner)):
            if obj is not None:
                obj.destroy()
