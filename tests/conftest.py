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


def assert_headers_name_units(folder):
    """Every CSV a run (or sweep) wrote names each column's unit in its header, `t [s]`, or is a text column
    named alone; none is a column output.table.UNITS does not know."""
    from granflow.output.table import bare, known, unit

    tables = sorted(Path(folder).rglob("*.csv"))
    assert tables, folder
    for path in tables:
        with open(path) as f:
            headings = f.readline().rstrip("\n").split(",")
        for h in headings:
            name = bare(h)
            assert known(name), f"{path.name}: column {name!r} has no unit in output/table.py's UNITS"
            assert h == (f"{name} [{unit(name)}]" if unit(name) else name), (path.name, h)
