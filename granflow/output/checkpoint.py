"""Checkpoints: the two last accepted states and the stepping state, one .npz per rank (a resume needs
the same mesh and number of ranks, which it checks), written atomically: every file is written beside
the old one first and only then moved over it, so a failed write (a full disk) keeps the last good
checkpoint. Each .npz carries the step it belongs to, so a mixed pair is detected."""
from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path
from typing import Dict, Optional

import numpy as np

from ..disk import WriteError, writing


class CheckpointError(Exception):
    """A checkpoint that cannot be resumed from (the message names the file and the cause)."""


def _paths(run_dir: Path, rank: int):
    folder = Path(run_dir) / "checkpoint"
    return folder, folder / f"rank{rank}.npz", folder / "state.json"


def write(run_dir: Path, comm, w_n, w_nm1, state: Dict[str, object]) -> None:
    """Every rank's file and then state.json, each written beside the old one and renamed over it once all
    are complete. A rank whose write fails (a full disk) fails all: every new file is removed, the old
    checkpoint stays whole, and each rank raises the WriteError of the first rank that failed."""
    folder, data, meta = _paths(run_dir, comm.rank)
    if comm.rank == 0:
        with writing(folder):
            folder.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    tmp, tmpm = data.with_name(data.stem + ".tmp.npz"), meta.with_suffix(".tmp")
    buffer = io.BytesIO()             # built in memory: a failed file write is then one clean OSError
    np.savez(buffer, w_n=w_n.x.array, w_nm1=w_nm1.x.array, step=np.array(state["step"]))
    failed = None
    try:
        with writing(tmp), open(tmp, "wb") as f:
            f.write(buffer.getbuffer())
            f.flush()
            os.fsync(f.fileno())
        if comm.rank == 0:
            with writing(tmpm):
                tmpm.write_text(json.dumps(dict(state, ranks=comm.size), indent=2))
    except WriteError as exc:
        failed = (exc.errno, exc.strerror, exc.filename)
    failures = [f for f in comm.allgather(failed) if f is not None]
    if failures:
        tmp.unlink(missing_ok=True)
        if comm.rank == 0:
            tmpm.unlink(missing_ok=True)
        raise WriteError(*failures[0])
    os.replace(tmp, data)              # every new file is complete before any old one is replaced
    comm.Barrier()
    if comm.rank == 0:
        os.replace(tmpm, meta)
    comm.Barrier()


def describe(run_dir: Path) -> Optional[str]:
    """The last good checkpoint, as a user reads it ("<folder> (t = 1.2 s, step 340)"), or None if there is
    none."""
    folder, _, meta = _paths(run_dir, 0)
    try:
        state = json.loads(meta.read_text())
        return f"{folder} (t = {float(state['t']):.6g} s, step {int(state['step'])})"
    except (OSError, ValueError, KeyError, TypeError):
        return None


def read(run_dir: Path, comm, w_n, w_nm1) -> Optional[Dict[str, object]]:
    folder, data, meta = _paths(run_dir, comm.rank)
    if not meta.is_file():
        return None
    try:
        state = json.loads(meta.read_text())
        ranks, step = state["ranks"], state["step"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{meta}: unreadable checkpoint state ({type(exc).__name__}: {exc})") from None
    if ranks != comm.size:
        raise CheckpointError(f"{meta}: written by {ranks} rank(s); resume with the same number "
                              f"(mpirun -n {ranks})")
    try:
        with np.load(data) as arrays:
            w_n_data, w_nm1_data = arrays["w_n"], arrays["w_nm1"]
            data_step = int(arrays["step"]) if "step" in arrays else step
    except FileNotFoundError:
        raise CheckpointError(f"{data}: missing (the checkpoint of rank {comm.rank})") from None
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as exc:
        raise CheckpointError(f"{data}: unreadable checkpoint data ({type(exc).__name__}: {exc})") from None
    if w_n_data.shape != w_n.x.array.shape or w_nm1_data.shape != w_nm1.x.array.shape:
        raise CheckpointError(f"{data}: written for another mesh or case ({w_n_data.size} values, this run has "
                              f"{w_n.x.array.size}); resume with the case and mesh of the run")
    if data_step != step:
        raise CheckpointError(f"{data}: holds step {data_step} but {meta.name} step {step}: an interrupted write "
                              "mixed two checkpoints")
    w_n.x.array[:] = w_n_data
    w_nm1.x.array[:] = w_nm1_data
    return state
