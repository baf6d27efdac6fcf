"""The case's solver.petsc_options checked against PETSc itself before any meshing: each option is set on
a throwaway SNES (with its KSP and PC) that reads it as the run's solver would, so a value PETSc rejects
(an unknown type name, a number that does not parse, a viewer it cannot open) is a case error naming the
key, not a PETSc traceback after the mesh is built. Options read only when the matrix is factorised
(MUMPS's mat_mumps_*) are not reached here; PETSc reports those at the first solve."""
from __future__ import annotations

import itertools
import re
from typing import Dict, Mapping

_serial = itertools.count()
_STACK_LINE = re.compile(r"^\w+\(\) at \S+:\d+$")


def _message(error) -> str:
    """PETSc's own explanation from a petsc4py error raised under the python error handler: its lines
    without the call stack's "Function() at file:line" entries."""
    lines = [re.sub(r"^\[\d+\]\s*", "", line).strip() for line in str(error).splitlines()[1:]]
    said = [line for line in lines if line and not _STACK_LINE.match(line)]
    return "; ".join(said) or f"PETSc error code {getattr(error, 'ierr', '?')}"


def rejected(options: Mapping[object, object]) -> Dict[str, str]:
    """{key: PETSc's message} for each option whose value the solver's objects reject when they read it."""
    from mpi4py import MPI
    from petsc4py import PETSc

    found = {}
    database = PETSc.Options()
    PETSc.Sys.pushErrorHandler("python")
    try:
        for key, value in options.items():
            prefix = f"granflow_check{next(_serial)}_"
            database[prefix + str(key)] = str(value)
            snes = PETSc.SNES().create(MPI.COMM_SELF)
            snes.setOptionsPrefix(prefix)
            try:
                snes.setFromOptions()
                ksp = snes.getKSP()
                ksp.setFromOptions()
                ksp.getPC().setFromOptions()
            except PETSc.Error as exc:
                found[str(key)] = _message(exc)
            finally:
                snes.destroy()
                database.delValue(prefix + str(key))
    finally:
        PETSc.Sys.popErrorHandler()
    return found
