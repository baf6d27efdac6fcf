import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
GRANFLOW = [sys.executable, "-m", "granflow.cli"]


def mpirun(n: int):
    """The mpirun prefix for n ranks (root needs --allow-run-as-root; one BLAS thread per rank)."""
    exe = shutil.which("mpirun")
    if exe is None:
        pytest.skip("no mpirun")
    cmd = [exe, "-n", str(n), "-x", "OPENBLAS_NUM_THREADS=1", "--oversubscribe"]
    if os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    return cmd


def run_cli(args, cwd, ranks=1, check=True, timeout=900):
    cmd = (mpirun(ranks) if ranks > 1 else []) + GRANFLOW + [str(a) for a in args]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    if check and proc.returncode != 0:
        raise AssertionError(f"{cmd} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc
