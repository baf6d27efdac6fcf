"""Checkpoints: the two last accepted states and the stepping state, one .npz per rank (a resume needs
the same mesh and number of ranks, which it checks), written atomically."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Dict, Optional

import numpy as np


def _paths(run_dir: Path, rank: int):
    folder = Path(run_dir) / "checkpoint"
    return folder, folder / f"rank{rank}.npz", folder / "state.json"


def write(run_dir: Path, comm, w_n, w_nm1, state: Dict[str, object]) -> None:
    folder, data, meta = _paths(run_dir, comm.rank)
    if comm.rank == 0:
        folder.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    tmp = data.with_name(data.stem + ".tmp.npz")
    np.savez(tmp, w_n=w_n.x.array, w_nm1=w_nm1.x.array)
    os.replace(tmp, data)
    comm.Barrier()
    if comm.rank == 0:
        payload = dict(state, ranks=comm.size)
        tmpm = meta.with_suffix(".tmp")
        tmpm.write_text(json.dumps(payload, indent=2))
        os.replace(tmpm, meta)
    comm.Barrier()


def read(run_dir: Path, comm, w_n, w_nm1) -> Optional[Dict[str, object]]:
    folder, data, meta = _paths(run_dir, comm.rank)
    if not meta.is_file():
        return None
    state = json.loads(meta.read_text())
    if state["ranks"] != comm.size:
        raise RuntimeError(f"{meta}: written by {state['ranks']} ranks; resume with the same number")
    arrays = np.load(data)
    if arrays["w_n"].shape != w_n.x.array.shape:
        raise RuntimeError(f"{data}: the checkpoint does not match this mesh")
    w_n.x.array[:] = arrays["w_n"]
    w_nm1.x.array[:] = arrays["w_nm1"]
    return state
