import os
import subprocess
import sys
from pathlib import Path

import pytest

import granflow  # noqa: F401  (MPI before any test module's dolfinx: granflow/__init__.py)
from granflow import fenicsx

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
GRANFLOW = [sys.executable, "-m", "granflow.cli"]


def mpirun(n: int):
    """The mpirun prefix for n ranks (granflow.fenicsx.mpirun: Open MPI's or MPICH's)."""
    cmd = fenicsx.mpirun(n)
    if cmd is None:
        pytest.skip("no mpirun")
    return cmd


def run_cli(args, cwd, ranks=1, check=True, timeout=900, binary=False):
    """`granflow ARGS` (under mpirun for ranks > 1); binary: stdout and stderr as bytes, as written ("\r" kept).
    The environment passed is Python's os.environ: this process's MPI has set variables in the C environment
    that would confuse a new mpirun."""
    cmd = (mpirun(ranks) if ranks > 1 else []) + GRANFLOW + [str(a) for a in args]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=not binary, timeout=timeout,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc
