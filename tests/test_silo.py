"""Silo discharge (issue 5) on coarse meshes, short discharges: outlet log, balances, samples, resume."""
import csv
import json

import pytest

from conftest import CASES, run_cli

COARSE = ["--set", "scene.mesh.size=0.008", "--set", "scene.mesh.outlet_size=0.003", "--set", "output.interval=0.25",
          "--quiet"]


def silo_run(tmp_path, name, end, extra=(), resume=None):
    out = tmp_path / name
    args = ["run", CASES / "silo_funnel.yaml", "--set", f"time.end_time={end}"] + COARSE + list(extra)
    args += ["--resume", resume] if resume else ["--out", out]
    run_cli(args, cwd=tmp_path)
    return resume or out


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("planar", [False, True], ids=["axisymmetric", "planar"])
def test_balances_close(tmp_path, planar):
    extra = ["--set", "scene.axisymmetric=false"] if planar else []
    out = silo_run(tmp_path, "silo", 1.0, extra)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed", s["message"]
    assert abs(s["granular_balance"]["relative_error"]) < 1e-3
    assert abs(s["fines_balance"]["relative_error"]) < 1e-3
    log = rows(out / "outlet.csv")
    assert len(log) == s["steps"]
    assert float(log[-1]["fraction_discharged"]) == pytest.approx(s["fraction_discharged"])
    assert float(log[-1]["cumulative_mass"]) == pytest.approx(s["granular_balance"]["discharged_mass"])
    assert 0 < s["fraction_discharged"] < 0.1


def test_no_percolation_keeps_the_stream_at_omega0(tmp_path):
    out = silo_run(tmp_path, "silo", 1.0, ["--set", "physics.segregation_params.percolation.law=thesis_linear",
                                           "--set", "physics.segregation_params.percolation.K=0"])
    log = rows(out / "outlet.csv")
    late = [float(r["outlet_fines_fraction"]) for r in log if float(r["t"]) > 0.2]
    assert late and all(abs(w / 0.2 - 1) < 5e-3 for w in late)


def test_stop_fraction_and_samples(tmp_path):
    out = silo_run(tmp_path, "silo", 5.0, ["--set", "operation.stop_fraction=0.02",
                                           "--set", "output.sample_volume=5e-6"])
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and "discharged" in s["message"]
    assert 0.02 <= s["fraction_discharged"] < 0.03 and s["time"] < 5.0
    samples = rows(out / "samples.csv")
    assert len(samples) == int(s["granular_balance"]["discharged_mass"] / 1450.0 / 5e-6)
    assert all(0 < float(r["fines_fraction"]) < 1 for r in samples)


def test_resumed_discharge_continues_the_log(tmp_path):
    fixed = ["--set", "time.dt_initial=0.02", "--set", "time.dt_min=0.02", "--set", "time.dt_max=0.02"]
    straight = silo_run(tmp_path, "straight", 1.0, fixed)
    part = silo_run(tmp_path, "part", 0.5, fixed)
    assert rows(part / "outlet.csv")                        # readable after the first part
    silo_run(tmp_path, "part", 1.0, fixed, resume=part)
    a, b = rows(straight / "outlet.csv"), rows(part / "outlet.csv")
    assert len(a) == len(b)
    assert float(b[-1]["cumulative_mass"]) == pytest.approx(float(a[-1]["cumulative_mass"]), rel=1e-6)
    s = json.loads((part / "summary.json").read_text())
    assert abs(s["granular_balance"]["relative_error"]) < 1e-3
