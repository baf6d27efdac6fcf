"""What the equal-order flow element costs per Newton iteration against Taylor-Hood (the structural
lever; not a test).

On each default scene's mesh, the monolithic Jacobian at the initial state (a split-coupled silo solves
it in two smaller parts) is assembled and factorised by MUMPS as a run does it (same options), once with
the Taylor-Hood velocity (P2, `solver.flow_element: taylor_hood`) and once with the equal-order element
(P1 velocity, its stabilisation M1s: `equal_order`): the medians of `--repeat` assemblies, numerical
factorisations and solves, the dofs and the nonzeros. The assembly is the run's (solver.JacobianMatrix: in
serial into dolfinx's CSR arrays, which the PETSc matrix shares); `petsc_insertion_ms` is the same
assembly inserted cell by cell through PETSc's MatSetValuesLocal (JacobianMatrix's MPI path).
`factorisation_mflop` and `factor_entries` are MUMPS's own counts (RINFOG(1), INFOG(29)): the
factorisation's floating-point work and its fill. `insertion_only_ms` assembles a one-point mass form of
the same mixed space into the same CSR arrays: what the assembly costs without the Jacobian's cell kernels.
The run's own Newton iteration also evaluates the residual ~3.5 times (l2 line search), which scales like
the assembly. What the element does to the answer and to the iterations a run takes is benchmarks/speed.py's.
Writes results/element_cost.{csv,json}.

    .venv/bin/python benchmarks/element_cost.py [--scenes drum silo] [--repeat 7]
"""
import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")       # as the granflow CLI runs: before BLAS loads
import numpy as np  # noqa: E402
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from _results import ROOT, write_table
from granflow.case import load_case
from granflow.geometry import build_mesh
from granflow.physics.model import Model
from granflow.solver import DEFAULT_OPTIONS, JacobianMatrix

CASES = {"drum": ROOT / "cases" / "drum.yaml", "silo": ROOT / "cases" / "silo_funnel.yaml"}


ELEMENTS = {"taylor_hood": 2, "equal_order": 1}     # the velocity's degree


def measure(scene, element, repeat):
    case = load_case(CASES[scene], [f"solver.flow_element={element}"])
    velocity_degree = ELEMENTS[element]
    model = Model(case, build_mesh(case, MPI.COMM_WORLD, None))
    model.initial_state()
    model.set_time(0.0)                 # the equal-order element's projection of grad p (M1s)
    jacobian = fem.form(model.J)
    matrix = JacobianMatrix(jacobian, model.bcs, MPI.COMM_WORLD)
    A = matrix.mat
    assemble = matrix.assemble
    inserted = JacobianMatrix(jacobian, model.bcs, MPI.COMM_WORLD, shared_csr=False)
    trial, test = ufl.TrialFunction(model.W), ufl.TestFunction(model.W)
    one_point = JacobianMatrix(fem.form(ufl.inner(trial, test) * ufl.dx(metadata={"quadrature_degree": 0})),
                               [], MPI.COMM_WORLD)

    ksp = PETSc.KSP().create(MPI.COMM_WORLD)
    prefix = f"element_cost_{scene}_{velocity_degree}_"
    ksp.setOptionsPrefix(prefix)
    opts = PETSc.Options()
    for key, value in DEFAULT_OPTIONS.items():
        if not key.startswith("snes_"):
            opts[prefix + key] = value
    assemble()
    ksp.setOperators(A)
    ksp.setFromOptions()
    b = A.createVecLeft()
    b.set(1.0)
    x = b.duplicate()
    ksp.solve(b, x)                 # the symbolic factorisation, once, as in a run
    assembly, factorisation, solve, insertion, insertion_only = [], [], [], [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        assemble()                  # new values: the next solve refactorises numerically
        t1 = time.perf_counter()
        ksp.solve(b, x)
        t2 = time.perf_counter()
        ksp.solve(b, x)             # the same factors: the triangular solves alone
        t3 = time.perf_counter()
        inserted.assemble()
        t4 = time.perf_counter()
        one_point.assemble()
        insertion_only.append(time.perf_counter() - t4)
        assembly.append(t1 - t0)
        solve.append(t3 - t2)
        factorisation.append((t2 - t1) - (t3 - t2))
        insertion.append(t4 - t3)
    assert (inserted.mat - A).norm(PETSc.NormType.INFINITY) == 0.0     # the same matrix either way
    factors = ksp.getPC().getFactorMatrix()
    info = A.getInfo()
    row = {"scene": scene, "element": element, "velocity_degree": velocity_degree, "cells": model.mesh.topology.index_map(2).size_global,
           "dofs": A.getSize()[0], "nonzeros": int(info["nz_used"]),
           "assembly_ms": 1e3 * float(np.median(assembly)), "factorisation_ms": 1e3 * float(np.median(factorisation)),
           "solve_ms": 1e3 * float(np.median(solve)), "petsc_insertion_ms": 1e3 * float(np.median(insertion)),
           "insertion_only_ms": 1e3 * float(np.median(insertion_only)),
           "factorisation_mflop": factors.getMumpsRinfog(1) / 1e6, "factor_entries": int(factors.getMumpsInfog(29)),
           "repeat": repeat}
    for key in DEFAULT_OPTIONS:
        opts.delValue(prefix + key)
    ksp.destroy()
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="+", default=list(CASES))
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()
    rows = []
    for scene in a.scenes:
        taylor_hood = measure(scene, "taylor_hood", a.repeat)
        equal_order = measure(scene, "equal_order", a.repeat)
        for r in (taylor_hood, equal_order):
            r["iteration_ms"] = r["assembly_ms"] + r["factorisation_ms"] + r["solve_ms"]
        for r in (taylor_hood, equal_order):
            r["iteration_cost_vs_taylor_hood"] = r["iteration_ms"] / taylor_hood["iteration_ms"]
            print(r)
        rows += [taylor_hood, equal_order]
    write_table("element_cost", rows)


if __name__ == "__main__":
    main()
