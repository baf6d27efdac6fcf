"""The FEniCSx API across the dolfinx releases granflow runs on: Debian 12's 0.5.2, Debian 13's 0.9 and
PyPI's 0.10/0.11 wheel (docs/platforms.md).

Every difference between them lives here, detected by what the installed dolfinx has (never by its version
string); the rest of granflow calls these functions, written in the newest release's shape.
"""
from __future__ import annotations

import functools
import glob
import inspect
import os
import shutil
import sys
from pathlib import Path
from typing import Sequence

import dolfinx
import numpy as np
import petsc4py
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
import dolfinx.fem.petsc as fem_petsc
from dolfinx.fem import assemble as csr_assembly
from mpi4py import MPI
from petsc4py import PETSc

from . import __version__
from .gmsh_api import module
from .native import loaded_library

# 0.7 on: elements are basix.ufl's and spaces come from fem.functionspace (0.5: ufl's elements, FunctionSpace)
BASIX_ELEMENTS = hasattr(fem, "functionspace")

# the Python MeshTags class (0.5: MeshTagsMetaClass), for annotations and isinstance
MeshTags = getattr(dmesh, "MeshTags", None) or getattr(dmesh, "MeshTagsMetaClass")


def _takes(function, name: str) -> bool:
    """`function` has a parameter `name` (False for a C++ binding without a signature, as 0.5's are)."""
    try:
        return name in inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False


def _keyword(function, *names: str) -> str:
    """The first of `names` that `function` takes as a keyword (an argument renamed between releases)."""
    for name in names:
        if _takes(function, name):
            return name
    raise TypeError(f"{function.__module__}.{function.__name__} takes none of {names}")


_LIFTING_SCALE = _keyword(fem_petsc.apply_lifting, "alpha", "scale")
_SET_BC_SCALE = _keyword(fem_petsc.set_bc, "alpha", "scale")
# 0.10 on: a PETSc vector is made for a function space V (before: for a linear form L)
_VECTOR_FROM_SPACE = _takes(fem_petsc.create_vector, "V")


# -- elements and spaces -------------------------------------------------------------------------------
def lagrange(mesh, degree: int, vector: bool = False):
    """The continuous Lagrange element of `degree` on the mesh's cells; `vector`: one component per
    geometric dimension."""
    if BASIX_ELEMENTS:
        import basix.ufl
        shape = (mesh.geometry.dim,) if vector else None
        return basix.ufl.element("Lagrange", mesh.basix_cell(), degree, shape=shape)
    make = ufl.VectorElement if vector else ufl.FiniteElement
    return make("Lagrange", mesh.ufl_cell(), degree)


def mixed(elements: Sequence):
    """The mixed element of `elements`, in their order (one element is itself)."""
    if len(elements) == 1:
        return elements[0]
    if BASIX_ELEMENTS:
        import basix.ufl
        return basix.ufl.mixed_element(list(elements))
    return ufl.MixedElement(list(elements))


def function_space(mesh, element):
    """The finite element space of `element` (lagrange, mixed) on `mesh`."""
    return fem.functionspace(mesh, element) if BASIX_ELEMENTS else fem.FunctionSpace(mesh, element)


def lagrange_space(mesh, degree: int = 1, vector: bool = False):
    return function_space(mesh, lagrange(mesh, degree, vector))


def collapse(subspace):
    """(the subspace as a space of its own, the indices of its dofs in the parent's local array): 0.11 gives
    the indices as a list with one array per cell type, of which granflow's meshes have one."""
    V, dofs = subspace.collapse()
    if isinstance(dofs, (list, tuple)) and dofs and not np.isscalar(dofs[0]):
        if len(dofs) != 1:
            raise ValueError(f"a mesh of {len(dofs)} cell types: granflow's meshes have one")
        dofs = dofs[0]
    return V, np.asarray(dofs)


# -- PETSc objects ----------------------------------------------------------------------------------
def petsc_vec(function) -> PETSc.Vec:
    """The PETSc vector that shares a Function's values (owned and ghosts)."""
    x = function.x
    return x.petsc_vec if hasattr(x, "petsc_vec") else function.vector


def create_vector(L) -> PETSc.Vec:
    """A ghosted PETSc vector for the compiled linear form L (its test function's space)."""
    return fem_petsc.create_vector(L.function_spaces[0]) if _VECTOR_FROM_SPACE else fem_petsc.create_vector(L)


def create_matrix(a) -> PETSc.Mat:
    """PETSc's matrix of the compiled bilinear form a (AIJ, distributed as its spaces)."""
    return fem_petsc.create_matrix(a)


def assemble_matrix(A: PETSc.Mat, a, bcs) -> None:
    """Add a's cell integrals into A; the rows and columns of the strong conditions get 1 on the diagonal."""
    fem_petsc.assemble_matrix(A, a, bcs=bcs)


def assemble_vector(b: PETSc.Vec, L) -> None:
    """Add L's integrals into b (owned and ghost entries; the caller adds the ghosts to their owners)."""
    fem_petsc.assemble_vector(b, L)


def apply_lifting(b: PETSc.Vec, a, bcs, x0, alpha: float) -> None:
    """b -= alpha A (g - x0) for each strong condition g (dolfinx's lifting, keyword renamed in 0.6)."""
    fem_petsc.apply_lifting(b, [a], bcs=[bcs], x0=[x0], **{_LIFTING_SCALE: alpha})


def set_bc(b: PETSc.Vec, bcs, x0, alpha: float) -> None:
    """b = alpha (g - x0) at the owned dofs of the strong conditions."""
    fem_petsc.set_bc(b, bcs, x0, **{_SET_BC_SCALE: alpha})


@functools.lru_cache(maxsize=None)
def petsc_function(name: str):
    """A function of the PETSc library this process loaded, by its C name (for what petsc4py does not wrap:
    SNESSetLagPreconditioner, PetscOptionsUsed); None where it cannot be found. The library is the one
    petsc4py mapped (found in /proc/self/maps: Debian's under PETSC_DIR, the PyPI wheel's inside its package)."""
    config = petsc4py.get_config()
    lib_dir, arch = config.get("PETSC_DIR", ""), config.get("PETSC_ARCH", "")
    also = glob.glob(os.path.join(lib_dir, arch, "lib", "libpetsc*.so*")) + \
        glob.glob(os.path.join(lib_dir, "lib", "libpetsc*.so*")) if lib_dir else []
    lib = loaded_library("libpetsc", name, also=also)
    return getattr(lib, name) if lib is not None else None


class SharedCSR:
    """dolfinx's own CSR matrix of a bilinear form, assembled in serial, and a PETSc SeqAIJ matrix built on
    its arrays (MatCreateSeqAIJWithArrays: PETSc reads the values where dolfinx writes them, no copy)."""

    def __init__(self, a, comm):
        self.a = a
        self.csr = csr_assembly.create_matrix(a)
        # PETSc's integer type for the structure (0.9's row pointers are int64: a copy, made once); the
        # values are dolfinx's own array (tests/test_platform.py checks that they stay shared)
        self._indptr = np.asarray(self.csr.indptr, dtype=PETSc.IntType)
        self._indices = np.asarray(self.csr.indices, dtype=PETSc.IntType)
        self._values = self.csr.data
        n = self._indptr.size - 1
        self.mat = PETSc.Mat().createAIJWithArrays((n, n), (self._indptr, self._indices, self._values), comm=comm)

    def zero(self) -> None:
        if hasattr(self.csr, "set_value"):
            self.csr.set_value(0.0)
        else:
            self.csr.set(0.0)

    def assemble(self, bcs) -> None:
        csr_assembly.assemble_matrix(self.csr, self.a, bcs=bcs)


# -- meshes ---------------------------------------------------------------------------------------------
def cell_sizes(mesh, cells: np.ndarray) -> np.ndarray:
    """The cells' size h (their longest edge)."""
    tdim = mesh.topology.dim
    if hasattr(mesh, "h"):
        return mesh.h(tdim, cells)
    from dolfinx.cpp.mesh import h
    return h(mesh._mesh if hasattr(mesh, "_mesh") else mesh, tdim, cells)


def _rows(adjacency) -> np.ndarray:
    """A dofmap as a 2-D array (one row per cell): 0.9 gives one, 0.5 an AdjacencyList of equal links."""
    if isinstance(adjacency, np.ndarray):
        return adjacency
    offsets = adjacency.offsets
    width = int(offsets[1] - offsets[0]) if offsets.size > 1 else 0
    return adjacency.array.reshape(-1, width) if width else adjacency.array.reshape(0, 0)


def geometry_cells(mesh) -> np.ndarray:
    """Each local cell's geometry nodes (indices into mesh.geometry.x), one row per cell."""
    geometry = mesh.geometry
    # 0.10 on: one dofmap per coordinate element (dofmaps; dofmap deprecated), the first is the mesh's
    return _rows(geometry.dofmaps[0] if hasattr(geometry, "dofmaps") else geometry.dofmap)


def dof_cells(V) -> np.ndarray:
    """Each local cell's dofs in V (block indices), one row per cell."""
    return _rows(V.dofmap.list)


def gmsh_to_mesh(model, comm, rank: int, gdim: int):
    """(mesh, cell tags, facet tags) of the gmsh model held on `rank` (0.10: io.gmsh, returning MeshData)."""
    try:
        from dolfinx.io import gmsh as gmsh_io
    except ImportError:
        gmsh_io = None
    if gmsh_io is None or not hasattr(gmsh_io, "model_to_mesh"):
        from dolfinx.io import gmshio as gmsh_io
    out = gmsh_io.model_to_mesh(model, comm, rank, gdim=gdim)
    if hasattr(out, "mesh"):
        return out.mesh, out.cell_tags, out.facet_tags
    return out


def write_meshtags(xdmf, tags, mesh) -> None:
    """Write tags on `mesh`'s geometry to an open XDMFFile (0.9 asks for the geometry)."""
    if _takes(xdmf.write_meshtags, "x"):
        xdmf.write_meshtags(tags, mesh.geometry)
    else:
        xdmf.write_meshtags(tags)


def interpolation_points(V) -> np.ndarray:
    """The reference points at which V's element interpolates (a method before 0.10, a property since)."""
    points = V.element.interpolation_points
    return points() if callable(points) else points


def expression(expr, V):
    """A compiled fem.Expression of `expr` at V's interpolation points (for Function.interpolate)."""
    return fem.Expression(expr, interpolation_points(V))


# -- MPI ------------------------------------------------------------------------------------------------
def mpirun(ranks: int):
    """The command prefix that starts `ranks` processes on the MPI this mpi4py runs on (Debian's Open MPI, or
    the PyPI stack's MPICH, whose mpirun is in the venv beside the interpreter), one BLAS thread each;
    None where there is no mpirun."""
    beside = Path(sys.executable).parent / "mpirun"
    exe = str(beside) if beside.exists() else shutil.which("mpirun")
    if exe is None:
        return None
    if "Open MPI" in MPI.Get_library_version():
        root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
        return [exe] + root + ["-n", str(ranks), "-x", "OPENBLAS_NUM_THREADS=1", "--oversubscribe"]
    return [exe, "-n", str(ranks), "-genv", "OPENBLAS_NUM_THREADS", "1"]       # MPICH's Hydra


# What an MPI launcher sets in each process it starts (Open MPI, PMIx, MPICH's Hydra).
LAUNCHER_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE")


def under_launcher() -> bool:
    """This process was started by mpirun (even -n 1): its terminal, if it has one, is the launcher's pty,
    whatever mpirun's own output goes to (a redirected log too)."""
    return any(v in os.environ for v in LAUNCHER_VARIABLES)


# -- the releases ----------------------------------------------------------------------------------------
# the dolfinx releases granflow is tested on (docs/platforms.md): Debian 12's, Debian 13's, PyPI's wheel
RELEASES = ("0.5", "0.9", "0.11")


def release() -> str:
    return ".".join(dolfinx.__version__.split(".")[:2])


def stack() -> str:
    """One line naming the installed stack (install.sh prints it; summary.json keeps it)."""
    gmsh = module()
    petsc = ".".join(str(v) for v in PETSc.Sys.getVersion())
    return f"dolfinx {dolfinx.__version__} | PETSc {petsc} | gmsh {gmsh.__version__} | granflow {__version__}"


def main() -> int:
    """`python -m granflow.fenicsx`: print the stack; exit 2 where dolfinx is not a supported release."""
    line, found = stack(), release()
    if found not in RELEASES:
        print(f"install.sh: {line}: dolfinx {found} is not a release granflow supports "
              f"({', '.join(RELEASES)}; docs/platforms.md)", file=sys.stderr)
        return 2
    print(f"install.sh: {line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
