"""`granflow run` at its edges: a folder that holds a run, --overwrite, the lock, --resume without a
checkpoint, --out that is a file, --version. Each is refused before any meshing (exit 2) with the folder named."""
import json
import os
import subprocess

import numpy as np

from conftest import CASES, run_cli

from granflow.case import load_case
from test_run_cli import COARSE_DRUM, drum_run
from granflow.output.table import read_rows


def test_a_folder_with_a_run_is_refused_and_overwrite_keeps_the_users_files(tmp_path):
    out = drum_run(tmp_path, "run", 0.02)
    mine = out / "plots" / "my_sketch.png"
    mine.write_bytes(b"not granflow's")
    (out / "notes.txt").write_text("mine")
    again = ["run", CASES / "drum.yaml", "--out", out, "--set", "time.end_time=0.02"] + COARSE_DRUM
    refused = run_cli(again, cwd=tmp_path, check=False)
    assert refused.returncode == 2
    assert str(out) in refused.stderr and "--overwrite" in refused.stderr and "--resume" in refused.stderr
    assert "cells" not in refused.stdout                           # refused before meshing
    run_cli(again + ["--overwrite"], cwd=tmp_path)
    assert mine.read_bytes() == b"not granflow's" and (out / "notes.txt").read_text() == "mine"
    assert (out / "plots" / "tumbler.png").is_file()
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    assert not (out / ".granflow.lock").exists()                  # released at the end


def test_a_folder_in_use_is_refused_naming_the_process(tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    holder = subprocess.Popen(["sleep", "60"])
    try:
        (out / ".granflow.lock").write_text(f"{holder.pid} {os.uname().nodename}\n")
        proc = run_cli(["run", CASES / "drum.yaml", "--out", out] + COARSE_DRUM, cwd=tmp_path, check=False)
        assert proc.returncode == 2 and str(holder.pid) in proc.stderr and "in use" in proc.stderr
    finally:
        holder.kill()
        holder.wait()
    # the holder is gone: its lock is stale and the next run takes it over
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", "time.end_time=0.01"] + COARSE_DRUM, cwd=tmp_path)
    assert not (out / ".granflow.lock").exists()


def test_resume_needs_a_checkpoint_and_out_must_be_a_folder(tmp_path):
    proc = run_cli(["run", CASES / "drum.yaml", "--resume", tmp_path / "nowhere"] + COARSE_DRUM, cwd=tmp_path,
                   check=False)
    assert proc.returncode == 2 and "no checkpoint" in proc.stderr and "nowhere" in proc.stderr
    assert not (tmp_path / "nowhere").exists()
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    proc = run_cli(["run", CASES / "drum.yaml", "--out", a_file] + COARSE_DRUM, cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "is a file" in proc.stderr


def test_version(tmp_path):
    from granflow import __version__
    proc = run_cli(["--version"], cwd=tmp_path)
    assert proc.stdout.strip() == f"granflow {__version__}"


def _interrupt(tmp_path, name, signum):
    """A drum run sent `signum` once it has taken a few steps; returns (process, its output, run folder)."""
    import signal
    import sys
    import time

    out = tmp_path / name
    cmd = [sys.executable, "-m", "granflow.cli", "run", str(CASES / "drum.yaml"), "--out", str(out),
           "--set", "time.end_time=5"] + [str(a) for a in COARSE_DRUM]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    deadline = time.time() + 300
    while time.time() < deadline:
        steps = out / "steps.csv"
        if steps.is_file() and len(steps.read_text().splitlines()) > 4:
            break
        time.sleep(0.2)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=300)
    assert signal.Signals(signum)                    # (a real signal number)
    return proc, stdout + stderr, out


def test_ctrl_c_ends_the_step_cleanly_and_the_run_resumes(tmp_path):
    """SIGINT: the current step ends, a checkpoint and summary.json (status interrupted) are written, one line
    says how to resume, exit 130, no traceback; the resumed run reaches the end."""
    import signal

    proc, text, out = _interrupt(tmp_path, "int", signal.SIGINT)
    assert proc.returncode == 130, text
    assert "Traceback" not in text and "--resume" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stop_reason"] == "interrupted"
    assert 0 < summary["time"] < 5 and (out / "checkpoint" / "state.json").is_file()
    assert "--resume" in (out / "run.log").read_text().splitlines()[-1]
    run_cli(["run", CASES / "drum.yaml", "--resume", out, "--set", "time.end_time=0.3"] + COARSE_DRUM, cwd=tmp_path)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


def test_a_signal_during_retried_steps_stops_the_run_at_once(tmp_path):
    """SIGTERM while a step is being retried (Newton allowed one iteration to a tolerance it cannot reach,
    dt_min 1e-30: ~100 halvings before the run would fail) ends the retries at the next attempt: exit 143,
    status interrupted, the last accepted state (t = 0) checkpointed; without it the run went on halving to
    dt_min and failed."""
    import signal
    import sys
    import time

    out = tmp_path / "retrying"
    cmd = [sys.executable, "-m", "granflow.cli", "run", str(CASES / "drum.yaml"), "--out", str(out), "--quiet",
           "--set", "time.end_time=1", "--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
           "--set", "solver.max_iterations=1", "--set", "solver.atol=1e-14", "--set", "solver.rtol=1e-14",
           "--set", "time.dt_min=1e-30"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    log = out / "run.log"
    deadline = time.time() + 300
    while time.time() < deadline and not (log.is_file() and "retrying smaller" in log.read_text()):
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM
    text = log.read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "being retried" in summary["message"], summary["message"]
    assert summary["steps"] == 0 and summary["rejected_steps"] < 90
    assert "not retried, the run was interrupted" in text and (out / "checkpoint" / "state.json").is_file()


def test_a_run_killed_by_sigkill_keeps_its_fields_and_resumes_to_every_output(tmp_path):
    """SIGKILL gives the run no chance to close anything: every output written before the kill stays
    readable (the field file is closed between outputs), and the resumed run ends with the whole series.
    The kill comes just after the first checkpoint (step 50, t = 0.5 s, written after that step's output),
    well before the next output (t = 0.75 s), so it never lands in a write."""
    import signal
    import sys
    import time

    from granflow.postprocess.fields import FieldSeries

    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "granflow.cli", "run", str(CASES / "drum.yaml"), "--out", str(out),
           "--set", "time.end_time=5"] + [str(a) for a in COARSE_DRUM] + ["--set", "output.interval=0.25"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    deadline = time.time() + 300
    while time.time() < deadline and not (out / "checkpoint" / "state.json").is_file():
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    killed = FieldSeries(out)
    assert not killed.lost and len(killed.times) == 3, killed.times     # 0, 0.25 and 0.5 s
    for i in range(len(killed.times)):
        assert all(np.all(np.isfinite(v)) for v in killed.at(i).values())
    run_cli(["run", "--resume", out, "--set", "time.end_time=1.0", "--quiet"], cwd=tmp_path)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    whole = FieldSeries(out)
    np.testing.assert_allclose(whole.times, np.arange(5) * 0.25, atol=1e-9)
    assert len(_grids(out / "fields.xdmf")) == 5          # ParaView's file: every output, once


def test_sigkill_in_the_middle_of_an_output_leaves_every_written_output_readable(tmp_path):
    """An output every step (one every ~15 ms here), killed at three moments: each time h5py opens the field
    file and every output in it has every field (an output the kill cut short is not in the file: FieldSeries
    counts only complete ones), and the resumed run completes."""
    import signal
    import sys
    import time

    import h5py

    from granflow.postprocess.fields import FieldSeries

    for i, wait in enumerate((1.0, 1.5, 2.0)):
        out = tmp_path / f"k{i}"
        cmd = [sys.executable, "-m", "granflow.cli", "run", str(CASES / "drum.yaml"), "--out", str(out),
               "--set", "time.end_time=5"] + [str(a) for a in COARSE_DRUM] + ["--set", "output.interval=0.01",
                                                                                "--set", "output.checkpoint_steps=5"]
        proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
        deadline = time.time() + 300
        while time.time() < deadline and not (out / "fields.xdmf").is_file():
            time.sleep(0.01)
        time.sleep(wait)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        with h5py.File(out / "fields.h5", "r") as h5:
            counts = {name: len(h5[f"Function/{name}"]) for name in h5["Function"]}
            for name in h5["Function"]:
                for key in h5[f"Function/{name}"]:
                    assert np.all(np.isfinite(h5[f"Function/{name}/{key}"][:])), (name, key)
        series = FieldSeries(out)
        assert not series.lost and len(series.times) >= min(counts.values()) > 5, counts
    end = round(json.loads((out / "checkpoint" / "state.json").read_text())["t"] + 0.1, 2)
    run_cli(["run", "--resume", out, "--set", f"time.end_time={end}", "--quiet"], cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and abs(summary["time"] - end) < 1e-9
    assert abs(FieldSeries(out).times[-1] - end) < 1e-9


def _folder_bytes(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_the_printed_resume_command_continues_the_run_as_it_was_started(tmp_path):
    """An interrupted run started with --set overrides prints `granflow run --resume DIR`; that command, with
    no case and no --set, continues with the overrides it was started with (its case.yaml), and may change
    the end time; a change of anything else, or another case, is refused naming the keys, and leaves the
    folder byte for byte as it was."""
    import signal

    proc, text, out = _interrupt(tmp_path, "int", signal.SIGINT)
    assert proc.returncode == 130 and f"granflow run --resume {out}" in text, text
    before = _folder_bytes(out)
    for refused, keys in ((["--set", "material.density=3000"], ["material.density"]),
                          (["--set", "scene.mesh.size=0.02", "--set", "time.dt_max=0.02"],
                           ["scene.mesh.size", "time.dt_max"]),
                          ([CASES / "silo_funnel.yaml"], ["scene.family"])):
        case = [a for a in refused if not str(a).startswith("--") and "=" not in str(a)]
        sets = [a for a in refused if a not in case]
        proc = run_cli(["run"] + case + ["--resume", out] + sets, cwd=tmp_path, check=False)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert all(k in proc.stderr for k in keys) and "Start a new run" in proc.stderr, proc.stderr
        assert _folder_bytes(out) == before
    end = round(json.loads((out / "summary.json").read_text())["time"] + 0.1, 2)     # 10 steps on
    run_cli(["run", "--resume", out, "--set", f"time.end_time={end}", "--quiet"], cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and abs(summary["time"] - end) < 1e-9
    resumed = load_case(out / "case.yaml")
    assert resumed.scene.mesh.size == 0.015 and resumed.time.dt_max == 0.01      # COARSE_DRUM's overrides
    assert run_cli(["run"], cwd=tmp_path, check=False).returncode == 2


def test_a_damaged_field_part_is_named_and_the_rest_kept(tmp_path):
    """A field file a kill damaged (its HDF5 superblock overwritten here) is left out of the series: the
    resumed run exits 0, one warning names the file, fields.xdmf holds every output of the readable parts."""
    out = drum_run(tmp_path, "run", 0.1)
    run_cli(["run", "--resume", out, "--set", "time.end_time=0.2"], cwd=tmp_path)
    with open(out / "fields.h5", "r+b") as f:
        f.write(b"\0" * 512)
    proc = run_cli(["run", "--resume", out, "--set", "time.end_time=0.3"], cwd=tmp_path)
    assert "fields.h5 cannot be read" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    times = [t for t, _, _ in _grids(out / "fields.xdmf")]
    assert times and min(times) > 0.1 - 1e-9 and abs(max(times) - 0.3) < 1e-9, times


def test_quiet_prints_nothing_and_the_json_on_stdout_is_strict(tmp_path):
    """A tumbler run with --quiet prints nothing on stdout (its report goes to files); `granflow report`
    prints strict JSON: the measures a 0.05 s run does not have are null, not NaN."""
    out = tmp_path / "quiet"
    proc = run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", "time.end_time=0.05"] + COARSE_DRUM,
                   cwd=tmp_path)
    assert proc.stdout == ""
    report = run_cli(["report", out], cwd=tmp_path).stdout

    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")
    values = json.loads(report, parse_constant=refuse)

    def leaves(v):
        return [x for item in v.values() for x in leaves(item)] if isinstance(v, dict) else \
            [x for item in v for x in leaves(item)] if isinstance(v, list) else [v]
    assert None in leaves(values)


def test_sigterm_exits_143_with_a_checkpoint(tmp_path):
    import signal

    proc, text, out = _interrupt(tmp_path, "term", signal.SIGTERM)
    assert proc.returncode == 143, text
    assert "Traceback" not in text
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert (out / "checkpoint" / "state.json").is_file()


def _resume(tmp_path, out, extra=()):
    return run_cli(["run", CASES / "drum.yaml", "--resume", out, "--set", "time.end_time=0.06"] + COARSE_DRUM
                   + list(extra), cwd=tmp_path, check=False)


def test_broken_checkpoints_are_messages_naming_the_file(tmp_path):
    out = drum_run(tmp_path, "run", 0.02)
    ckpt = out / "checkpoint"
    data, meta = ckpt / "rank0.npz", ckpt / "state.json"
    good_data, good_meta = data.read_bytes(), meta.read_text()
    # another mesh: a case change is refused before the checkpoint is read (the resume test above); a
    # checkpoint of another mesh's run put in the folder is named by the checkpoint's own check
    other = drum_run(tmp_path, "other", 0.02, extra=["--set", "scene.mesh.size=0.012"])
    data.write_bytes((other / "checkpoint" / "rank0.npz").read_bytes())
    proc = _resume(tmp_path, out)
    assert proc.returncode == 2 and "another mesh" in proc.stderr and "rank0.npz" in proc.stderr
    # a truncated .npz
    data.write_bytes(good_data[: len(good_data) // 2])
    proc = _resume(tmp_path, out)
    assert proc.returncode == 2 and "rank0.npz" in proc.stderr and "Traceback" not in proc.stderr
    # a missing .npz
    data.unlink()
    proc = _resume(tmp_path, out)
    assert proc.returncode == 2 and "missing" in proc.stderr
    # a broken state.json, then one written by two ranks
    data.write_bytes(good_data)
    meta.write_text(good_meta[:20])
    proc = _resume(tmp_path, out)
    assert proc.returncode == 2 and "state.json" in proc.stderr and "Traceback" not in proc.stderr
    meta.write_text(good_meta.replace('"ranks": 1', '"ranks": 2'))
    proc = _resume(tmp_path, out)
    assert proc.returncode == 2 and "mpirun -n 2" in proc.stderr
    meta.write_text(good_meta)
    assert _resume(tmp_path, out).returncode == 0


def test_a_full_disk_is_a_message_and_keeps_the_last_checkpoint(tmp_path):
    """A write that fails for lack of space (the next checkpoint's file on /dev/full, a real ENOSPC, where no
    tmpfs can be mounted: tests/test_full_disk.py) ends the run with exit 4 and "No space left on device",
    and the last good checkpoint is still there to resume from."""
    out = drum_run(tmp_path, "run", 0.02)
    before = (out / "checkpoint" / "state.json").read_text()
    full = out / "checkpoint" / "rank0.tmp.npz"
    full.symlink_to("/dev/full")
    proc = _resume(tmp_path, out)
    assert proc.returncode == 4, proc.stdout + proc.stderr
    assert "No space left on device" in proc.stderr and "checkpoint" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert (out / "checkpoint" / "state.json").read_text() == before
    assert not full.exists() and not full.is_symlink()          # the failed temporary is removed
    assert _resume(tmp_path, out).returncode == 0


def test_a_resumed_run_is_one_record_of_the_whole_run(tmp_path):
    """A run killed after its checkpoint logged steps past it; resumed, steps.csv and outlet.csv hold each
    step once (as an uninterrupted run's), and summary.json's step statistics and cost cover the whole run."""
    import shutil

    silo = ["--set", "scene.mesh.size=0.008", "--set", "scene.mesh.outlet_size=0.003", "--set", "output.interval=0.25",
            "--set", "time.dt_initial=0.02", "--set", "time.dt_min=0.02", "--set", "time.dt_max=0.02", "--quiet"]
    straight, part = tmp_path / "straight", tmp_path / "part"
    run_cli(["run", CASES / "silo_funnel.yaml", "--out", straight, "--set", "time.end_time=0.6"] + silo, cwd=tmp_path)
    run_cli(["run", CASES / "silo_funnel.yaml", "--out", part, "--set", "time.end_time=0.3"] + silo, cwd=tmp_path)
    first = json.loads((part / "summary.json").read_text())
    # the kill: the folder as it was at 0.3 s but with the log rows of a run that went on to 0.5 s
    late = tmp_path / "late"
    run_cli(["run", CASES / "silo_funnel.yaml", "--out", late, "--set", "time.end_time=0.5"] + silo, cwd=tmp_path)
    for name in ("steps.csv", "outlet.csv"):
        shutil.copy(late / name, part / name)
    run_cli(["run", CASES / "silo_funnel.yaml", "--resume", part, "--set", "time.end_time=0.6"] + silo, cwd=tmp_path)

    def rows(folder, name):
        return read_rows(folder / name)
    for name in ("steps.csv", "outlet.csv"):
        a, b = rows(straight, name), rows(part, name)
        assert [r["t"] for r in a] == [r["t"] for r in b], name
    s, p = (json.loads((f / "summary.json").read_text()) for f in (straight, part))
    assert p["steps"] == s["steps"] == len(rows(part, "steps.csv"))
    assert p["dt"] == s["dt"] and p["newton_iterations_per_step"]["max"] == s["newton_iterations_per_step"]["max"]
    # the counters of the part before the checkpoint are carried over, and its cost
    for key in ("newton_iterations_total", "lu_factorisations", "krylov_iterations", "rejected_attempts"):
        assert p[key] == s[key], key
    for key in ("wall_time", "cpu_time"):
        assert p[key] > first[key], key


def test_progress_to_a_file_is_lines_with_the_fraction_discharged(tmp_path):
    """Not a terminal: whole progress lines (no carriage returns, at most one per 10 s of wall time), and a
    silo's line shows the fraction discharged."""
    proc = run_cli(["run", CASES / "silo_funnel.yaml", "--out", tmp_path / "s", "--set", "time.end_time=0.1",
                    "--set", "scene.mesh.size=0.008", "--set", "scene.mesh.outlet_size=0.003"], cwd=tmp_path)
    assert "\r" not in proc.stdout
    progress = [line for line in proc.stdout.splitlines() if line.startswith("t = ")]
    assert progress and all("discharged" in line and "ETA" in line for line in progress)


def test_the_eta_is_the_mean_pace_of_this_part_not_the_setup_nor_an_earlier_part():
    """remaining_time: the simulated time left at the mean pace of the running part since its ETA_STEPS-th
    step (not its setup, nor a part before a resume), for a silo the sooner of that and the stop fraction at
    the mean discharge rate; a run shows "—" for its part's first 2 ETA_STEPS steps."""
    import pytest

    from granflow.monitors import ETA_STEPS, Eta, StepRecord, remaining_time
    from granflow.stepper import StepResult
    assert remaining_time(None, (120.0, 7.0, None), 10.0, 0.95) is None
    # a resumed part from t = 5 s at 0.1 s a wall second after its first steps (which took 30 s): the mean
    # pace since its ETA_STEPS-th step
    assert remaining_time((130.0, 6.0, None), (140.0, 7.0, None), 10.0, 0.95) == pytest.approx((10.0 - 7.0) / 0.1)
    # a silo discharging 1 % a wall second: the sooner of the end time and the stop fraction
    assert remaining_time((100.0, 1.0, 0.3), (120.0, 3.0, 0.5), 120.0, 0.95) == pytest.approx((0.95 - 0.5) / 0.01)
    # the run: "—" for the first 2 ETA_STEPS steps, then the pace since the ETA_STEPS-th, one wall second a step
    eta = Eta(10.0)
    for step in range(1, 2 * ETA_STEPS + 1):
        record = StepRecord(StepResult(0.1 * step, 0.1, step, 2, 0), 1.0, "rotation", wall_time=1000.0 + step)
        eta.after_step(record)
        assert (record.eta is None) == (step < 2 * ETA_STEPS), step
    assert record.eta == pytest.approx((10.0 - 0.1 * 2 * ETA_STEPS) / 0.1)


def _grids(xdmf):
    """[(time, {attribute name: 'file:/path'}, geometry 'file:/path')] of a fields XDMF written by granflow."""
    import xml.etree.ElementTree as ET

    out = []
    for grid in ET.parse(xdmf).getroot().iter("Grid"):
        if grid.get("GridType") != "Uniform":
            continue
        attrs = {a.get("Name"): a.find("DataItem").text for a in grid.findall("Attribute")}
        out.append((float(grid.find("Time").get("Value")), attrs, grid.find("Geometry/DataItem").text))
    return out


def _dataset(folder, ref):
    import h5py
    name, path = ref.split(":")
    with h5py.File(folder / name, "r") as h5:
        return h5[path][:]


def test_paraview_files_hold_every_field_on_one_grid_over_the_whole_run(tmp_path):
    """fields.xdmf: one grid per output time carrying every field (ParaView showed one block per field),
    over both parts of a resumed run, as the tumbler report's measures are; fields_lab.xdmf: the mesh turned into the lab frame (vertex
    coordinates = the solver's rotated by the lab angle), u_lab in lab axes, no tumbler-frame u."""
    import numpy as np
    from granflow import frames
    from granflow.postprocess.tumbler import rotation_matrix

    out = drum_run(tmp_path, "run", 0.1)
    run_cli(["run", CASES / "drum.yaml", "--resume", out, "--set", "time.end_time=0.2"] + COARSE_DRUM, cwd=tmp_path)
    grids = _grids(out / "fields.xdmf")
    times = [g[0] for g in grids]
    assert times == sorted(times) and times[0] == 0.0 and abs(times[-1] - 0.2) < 1e-9 and len(times) == 5
    names = {"u", "u_lab", "p", "theta", "phi", "eta", "shear_rate", "inertial_number"}
    assert all(set(attrs) == names for _, attrs, _ in grids)
    assert any("fields_from_" in ref for _, attrs, _ in grids for ref in attrs.values())   # the resumed part
    lab = _grids(out / "fields_lab.xdmf")
    assert [g[0] for g in lab] == times and all(set(a) == names - {"u"} for _, a, _ in lab)
    t, attrs, geometry = lab[-1]
    x = _dataset(out, grids[-1][2])[:, :2]
    R = rotation_matrix(frames.lab_rotation_angle(t, 0.3))
    assert np.allclose(_dataset(out, geometry), x @ R.T, atol=1e-12)
    u_solver = _dataset(out, grids[-1][1]["u_lab"])[:, :2]
    assert np.allclose(_dataset(out, attrs["u_lab"])[:, :2], u_solver @ R.T, atol=1e-12)
    # the tumbler report after the resume reads both parts: it covers 0 to 0.2 s, not only the first part
    report = json.loads((out / "report.json").read_text())
    assert report["times"][0] == 0.0 and abs(report["times"][1] - 0.2) < 1e-9


def test_an_unwritable_out_is_an_environment_error(tmp_path):
    """--out where nothing can be created (sysfs refuses even root) exits 4 naming the folder, before meshing."""
    proc = run_cli(["run", CASES / "drum.yaml", "--out", "/sys/granflow_run"] + COARSE_DRUM, cwd=tmp_path,
                   check=False)
    assert proc.returncode == 4 and "/sys/granflow_run" in proc.stderr and "cannot write" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_failed_factorisation_names_mumps_error_and_the_option(tmp_path):
    """MUMPS's memory per process capped at 1 MB (mat_mumps_icntl_23) cannot factorise the default drum's
    system: the failure names MUMPS's INFOG(1) and the option to change, not only SNES's reason (which read
    DIVERGED_LINE_SEARCH after 0 iterations). A smaller step cannot mend that: the run stops at its first
    attempt (it was cut down to dt_min before)."""
    out = tmp_path / "capped"
    proc = run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "time.end_time=0.01",
                    "--set", "solver.petsc_options.mat_mumps_icntl_23=1"], cwd=tmp_path, check=False)
    assert proc.returncode == 3
    assert "MUMPS INFOG(1) = -19" in proc.stderr and "mat_mumps_icntl_23" in proc.stderr
    assert "a smaller step cannot mend" in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["steps"] == 0 and summary["rejected_steps"] == 1


def _signal_when(tmp_path, args, ready, signals, gap=0.3):
    """`granflow run ARGS` sent `signals` (gap seconds apart) once ready(out) holds; (process, stdout, stderr)."""
    import sys
    import time

    cmd = [sys.executable, "-m", "granflow.cli", "run"] + [str(a) for a in args]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    deadline = time.time() + 300
    while time.time() < deadline and not ready() and proc.poll() is None:
        time.sleep(0.02)
    for signum in signals:
        time.sleep(gap)
        proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=300)
    return proc, stdout, stderr


def test_ctrl_c_while_meshing_is_one_line(tmp_path):
    """Ctrl-C while gmsh meshes (a fine silo mesh, seconds of meshing; the signal 0.3 s after the run
    folder's lock appears, before any cell count is printed): gmsh does not take SIGINT away, the run ends
    with one line naming what it was doing, exit 130, the lock released and no partial mesh left."""
    import signal

    out = tmp_path / "fine"
    args = [CASES / "silo_funnel.yaml", "--out", out, "--set", "scene.mesh.size=0.0005",
            "--set", "scene.mesh.max_cells=2000000"]
    proc, stdout, stderr = _signal_when(tmp_path, args, lambda: (out / ".granflow.lock").is_file(), [signal.SIGINT])
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert proc.returncode == 130, stdout + stderr
    assert lines == ["granflow: interrupted by SIGINT while meshing and compiling the forms"], stderr
    assert "cells" not in stdout and not (out / ".granflow.lock").exists()
    assert not list(tmp_path.rglob("*.tmp.msh"))


def test_a_second_ctrl_c_stops_at_once_with_one_line(tmp_path):
    """The first Ctrl-C asks the run to end its step; a second one stops it at once: no traceback, exit 130,
    one line naming the last checkpoint, or, where the second comes after the step ended (these steps are
    short), the run's own line and one saying the views and reports, which a signal waits for (a Ctrl-C
    inside `import h5py` was printed as "Exception ignored"), were finished first."""
    import signal

    out = tmp_path / "twice"
    args = [CASES / "drum.yaml", "--out", out, "--set", "time.end_time=5", "--set", "output.checkpoint_steps=2"] \
        + COARSE_DRUM
    steps = out / "steps.csv"
    proc, stdout, stderr = _signal_when(tmp_path, args, lambda: steps.is_file() and
                                        len(steps.read_text().splitlines()) > 4, [signal.SIGINT, signal.SIGINT],
                                        gap=0.05)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert proc.returncode == 130 and "Traceback" not in stderr, stderr
    assert f"granflow run --resume {out}" in lines[0], stderr
    if len(lines) == 1:
        assert lines[0].startswith("granflow: interrupted by SIGINT during the run"), stderr
    else:                     # held while the views and reports were written, which were finished first
        assert len(lines) == 2 and "checkpoint written" in lines[0], stderr
        assert lines[1] == "granflow: interrupted by SIGINT while writing the views and reports: they were " \
                           "finished first", stderr
        assert (out / "fields.xdmf").is_file() and (out / "report.json").is_file()
