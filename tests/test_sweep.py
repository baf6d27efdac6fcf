"""`granflow sweep`: validation before running, one folder per member, the combined table, a resumed sweep
keeps finished runs; the power-law fit and the drum flow-rate number against hand values."""
import json
import math

from conftest import CASES, assert_headers_name_units, run_cli
from test_run_cli import COARSE_DRUM

from granflow.postprocess.tumbler import flow_rate_number, segmental_angle
from granflow.sweep import power_law
from granflow.output.table import read_rows


def test_sweep_runs_every_member_and_resumes(tmp_path):
    out = tmp_path / "sweep"
    common = [a for a in COARSE_DRUM if a != "--quiet"] + ["--set", "time.end_time=0.03"]
    args = ["sweep", CASES / "drum.yaml", "--vary", "operation.rotation_speed=0.3,-0.6", "--out", out,
            "--jobs", "2"] + common
    run_cli(args, cwd=tmp_path)
    rows = read_rows(out / "sweep.csv")
    assert_headers_name_units(out)
    assert [r["operation.rotation_speed"] for r in rows] == ["0.3", "-0.6"]
    assert all(r["status"] == "completed" and int(r["steps"]) == 3 for r in rows)
    folders = [out / r["run"] for r in rows]
    assert [f.name for f in folders] == ["drum__rotation_speed-0.3", "drum__rotation_speed--0.6"]
    for f in folders:
        case = (f / "case.yaml").read_text()
        assert "end_time: 0.03" in case
    stamps = [(f / "summary.json").stat().st_mtime for f in folders]
    run_cli(args, cwd=tmp_path)                       # finished members are kept, not rerun
    assert [(f / "summary.json").stat().st_mtime for f in folders] == stamps
    assert json.loads((out / "sweep.json").read_text())["runs"][1]["rejected_steps"] == 0


def test_sweep_validates_every_member_first(tmp_path):
    proc = run_cli(["sweep", CASES / "drum.yaml", "--vary", "operation.rotation_speed=0.3,fast",
                    "--out", tmp_path / "s"], cwd=tmp_path, check=False)
    assert proc.returncode == 2
    assert "drum.yaml" in proc.stderr and "operation.rotation_speed" in proc.stderr
    assert not (tmp_path / "s").exists()


def test_power_law_fit_and_flow_rate_number():
    fit = power_law([0.3, 0.6, 0.9, 1.2], [2.0 * w ** 0.37 for w in (0.3, 0.6, 0.9, 1.2)])
    assert math.isclose(fit["exponent"], 0.37, rel_tol=1e-10) and math.isclose(fit["prefactor"], 2.0, rel_tol=1e-10)
    assert power_law([0.3], [1.0]) is None
    assert math.isclose(segmental_angle(0.5), math.pi, rel_tol=1e-12)
    a = segmental_angle(0.35)
    assert math.isclose(a - math.sin(a), 2 * math.pi * 0.35, rel_tol=1e-12)
    # Q' = omega D^2/8 (1 - sin a/a) / (d sqrt(g d)) by hand: half fill, D = 0.2, d = 1e-3, omega = 0.5
    q = 0.5 * 0.04 / 8 / (1e-3 * math.sqrt(9.81e-3))
    assert math.isclose(flow_rate_number(0.5, 0.2, 1e-3, math.pi, 9.81), q, rel_tol=1e-12)


def test_a_malformed_vary_is_an_error_not_a_traceback(tmp_path):
    proc = run_cli(["sweep", CASES / "drum.yaml", "--vary", "operation.rotation_speed", "--out", tmp_path / "s"],
                   cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "--vary" in proc.stderr and "KEY.PATH=V1,V2" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_sweep_stops_at_ctrl_c_with_its_members_and_the_same_command_resumes_them(tmp_path):
    """SIGINT to the sweep (the terminal's Ctrl-C reaches it alone: members run in their own sessions) is
    passed on once to the running members, which end their step with a checkpoint; the sweep exits 130 with
    one line and sweep.json marked incomplete, no traceback. The same command resumes both members from
    their checkpoints (run.log says so) to the end. --jobs 0 and -1 are refused."""
    import os
    import signal
    import subprocess
    import time

    from conftest import GRANFLOW

    out = tmp_path / "sweep"
    common = [a for a in COARSE_DRUM if a != "--quiet"] + ["--set", "time.end_time=0.6"]
    args = ["sweep", CASES / "drum.yaml", "--vary", "operation.rotation_speed=0.3,-0.6", "--out", out,
            "--jobs", "2"] + common
    folders = [out / "drum__rotation_speed-0.3", out / "drum__rotation_speed--0.6"]
    proc = subprocess.Popen(GRANFLOW + [str(a) for a in args], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 300
    while time.time() < deadline and not all((f / "steps.csv").is_file() and
                                             len((f / "steps.csv").read_text().splitlines()) > 3 for f in folders):
        time.sleep(0.1)
    for f in folders:            # each member (its pid in its lock) runs in a session of its own
        member = int((f / ".granflow.lock").read_text().split()[0])
        assert os.getsid(member) != os.getsid(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)          # as a terminal's Ctrl-C: to the sweep's whole process group
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout + stderr
    assert "Traceback" not in stdout + stderr and "interrupted by SIGINT" in stdout.splitlines()[-1], stdout
    result = json.loads((out / "sweep.json").read_text())
    assert not result["complete"] and result["stopped"] == "interrupted by SIGINT"
    for f in folders:
        summary = json.loads((f / "summary.json").read_text())
        assert summary["status"] == "interrupted" and summary["time"] < 0.6, summary["status"]
    run_cli(args, cwd=tmp_path)
    for f in folders:
        assert "resumed from" in (f / "run.log").read_text()
        assert json.loads((f / "summary.json").read_text())["status"] == "completed"
    assert json.loads((out / "sweep.json").read_text())["complete"]
    for jobs in ("0", "-1"):
        bad = run_cli(args[:-len(common) - 1] + [jobs] + common, cwd=tmp_path, check=False)
        assert bad.returncode == 2 and "--jobs" in bad.stderr and "Traceback" not in bad.stderr, bad.stderr
