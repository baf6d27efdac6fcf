"""`granflow run` end to end on a coarse drum: outputs, restart, serial against mpirun -n 2."""
import json

import h5py
import numpy as np
import pytest

from conftest import CASES, run_cli

DT = 0.01
COARSE_DRUM = ["--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
               "--set", "physics.rheology.theta_initial=1.2",
               "--set", f"time.dt_initial={DT}", "--set", f"time.dt_min={DT}", "--set", f"time.dt_max={DT}",
               "--set", "output.interval=0.05", "--quiet"]


def drum_run(tmp_path, name, end_time, ranks=1, extra=()):
    out = tmp_path / name
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", f"time.end_time={end_time}"]
            + COARSE_DRUM + list(extra), cwd=tmp_path, ranks=ranks)
    return out


def last_fields(run_dir):
    """{field: {rounded vertex coordinate: value}} at the last output time."""
    with h5py.File(run_dir / "fields.h5", "r") as h5:
        x = h5["Mesh/mesh/geometry"][:]
        keys = {}
        for name in h5["Function"]:
            times = sorted(h5[f"Function/{name}"].keys(), key=lambda k: float(k.replace("_", ".")))
            keys[name] = h5[f"Function/{name}/{times[-1]}"][:]
    index = [tuple(np.round(p[:2], 9)) for p in x]
    return {name: dict(zip(index, values)) for name, values in keys.items()}


def test_run_outputs(tmp_path):
    out = drum_run(tmp_path, "run", 0.1)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps"] == 10
    assert summary["blocks"] == ["flow", "temperature", "interface"]
    assert abs(summary["granular_volume"]["relative_error"]) < 1e-10
    assert summary["dofs"] > 0 and summary["cells"] > 0 and summary["ranks"] == 1
    assert (out / "case.yaml").is_file() and (out / "steps.csv").is_file()
    fields = last_fields(out)
    assert set(fields) == {"u", "u_lab", "p", "theta", "phi", "eta", "shear_rate", "inertial_number"}
    for name, values in fields.items():
        assert np.all(np.isfinite(np.array(list(values.values())))), name


def test_restart_matches_uninterrupted(tmp_path):
    straight = drum_run(tmp_path, "straight", 0.2)
    part = drum_run(tmp_path, "part", 0.1)
    run_cli(["run", CASES / "drum.yaml", "--resume", part, "--set", "time.end_time=0.2"] + COARSE_DRUM,
            cwd=tmp_path)
    a = np.load(straight / "checkpoint" / "rank0.npz")["w_n"]
    b = np.load(part / "checkpoint" / "rank0.npz")["w_n"]
    assert json.loads((part / "summary.json").read_text())["steps"] == 20
    assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(a))


@pytest.mark.mpi
def test_serial_and_two_ranks_agree(tmp_path):
    serial = last_fields(drum_run(tmp_path, "serial", 0.2))
    parallel = last_fields(drum_run(tmp_path, "parallel", 0.2, ranks=2))
    assert json.loads((tmp_path / "parallel" / "summary.json").read_text())["ranks"] == 2
    for name in ("u", "p", "theta", "phi"):
        s, p = serial[name], parallel[name]
        assert set(s) == set(p), name
        a = np.array([s[k] for k in s])
        b = np.array([p[k] for k in s])
        scale = np.max(np.abs(a))
        assert np.max(np.abs(a - b)) <= 1e-8 * scale, (name, np.max(np.abs(a - b)) / scale)
