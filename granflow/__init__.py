"""granflow: dense granular flow and size segregation in tumblers and silos."""
# MPI before anything imports dolfinx: PyPI's dolfinx wheel links the MPI library that PyPI's mpich wheel puts
# in the venv's lib/, which only mpi4py knows how to find; once mpi4py has loaded it, dolfinx resolves to it
from mpi4py import MPI  # noqa: F401,E402

__version__ = "0.1.0"
