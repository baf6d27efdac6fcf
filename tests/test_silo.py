"""Silo discharge on coarse meshes, short discharges: outlet log, balances, samples, resume."""
import csv
import json

import h5py
import pytest

from conftest import CASES, assert_headers_name_units, run_cli
from granflow.case import load_case
from granflow.output.table import read_rows

COARSE = ["--set", "scene.mesh.size=0.008", "--set", "scene.mesh.outlet_size=0.003", "--set", "output.interval=0.25",
          "--quiet"]


def silo_run(tmp_path, name, end, extra=(), resume=None):
    out = tmp_path / name
    args = ["run", CASES / "silo_funnel.yaml", "--set", f"time.end_time={end}"] + COARSE + list(extra)
    args += ["--resume", resume] if resume else ["--out", out]
    run_cli(args, cwd=tmp_path)
    return resume or out


def rows(path):
    return read_rows(path)


@pytest.mark.parametrize("planar", [False, True], ids=["axisymmetric", "planar"])
def test_balances_close(tmp_path, planar):
    """The level set and the fines are conservative discretisations: tested with 1, each residual is the
    change of the volume inside plus what crossed the outlet (and, for phi, an open top: interface.
    top_outflow), so the balances close to the Newton tolerance, not to the mesh's error. At atol = rtol =
    1e-10 both are below 1e-9 (measured: 2e-12 and 3e-12; the planar silo's 6.6e-6 of phi through its top
    left the granular balance 3.3e-6 open while the balance did not count it)."""
    extra = ["--set", "scene.axisymmetric=false", "--set", "operation.planar_depth=0.1"] if planar else []
    out = silo_run(tmp_path, "silo", 1.0, extra + ["--set", "solver.atol=1e-10", "--set", "solver.rtol=1e-10"])
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed", s["message"]
    assert abs(s["granular_balance"]["relative_error"]) < 1e-9
    assert abs(s["fines_balance"]["relative_error"]) < 1e-9
    log = rows(out / "outlet.csv")
    assert len(log) == s["steps"]
    assert float(log[-1]["fraction_discharged"]) == pytest.approx(s["fraction_discharged"])
    assert float(log[-1]["cumulative_mass"]) == pytest.approx(s["granular_balance"]["discharged_mass"])
    assert 0 < s["fraction_discharged"] < 0.1
    assert_headers_name_units(out)


def test_a_slow_discharge_keeps_its_surface(tmp_path):
    """A feeder's slow discharge: the mass-flow silo at outlet_rate 1e-7 m^3/s, its own speed 1.3e-5 m/s. With
    that for L1's gamma_r its surface kept no profile (phi 1.31, the run failed at 0.83 s); the default
    gamma_r is at least physics.interface_params.reinit_speed_min."""
    out = tmp_path / "slow"
    run_cli(["run", CASES / "silo_mass.yaml", "--out", out, "--quiet", "--set", "operation.outlet_rate=1e-7",
             "--set", "time.end_time=3", "--set", "output.interval=1.0"], cwd=tmp_path)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed", s["message"]
    assert abs(s["granular_balance"]["relative_error"]) < 1e-5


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
    assert s["status"] == "completed" and "discharged" in s["message"] and s["stop_reason"] == "stop_fraction"
    assert 0.02 <= s["fraction_discharged"] < 0.03 and s["time"] < 5.0
    samples = rows(out / "samples.csv")
    assert len(samples) == int(s["granular_balance"]["discharged_mass"] / 1450.0 / 5e-6)
    assert all(0 < float(r["fines_fraction"]) < 1 for r in samples)
    assert {r["samples_mode"] for r in samples} == {"fixed_volume"}


def test_stop_when_sampled_stops_at_the_last_sample_with_the_same_samples(tmp_path):
    """operation.stop_when_sampled: with 3 samples of 5 ml the run stops on the step that completes the
    third (the cumulative discharge passes 15 ml there and not on the step before), and its samples are
    the first 3 of a run that goes on (the same steps up to there: equal to round-off)."""
    sampling = ["--set", "output.sample_volume=5e-6", "--set", "output.samples=3"]
    stopped = silo_run(tmp_path, "stopped", 5.0, sampling + ["--set", "operation.stop_when_sampled=true"])
    s = json.loads((stopped / "summary.json").read_text())
    assert s["status"] == "completed" and s["stop_reason"] == "sampled", s["message"]
    mass = [float(r["cumulative_mass"]) for r in rows(stopped / "outlet.csv")]
    assert mass[-2] < 1450.0 * 15e-6 * (1 - 1e-12) <= mass[-1] * (1 + 1e-12)
    going_on = silo_run(tmp_path, "going_on", s["time"] + 0.5,
                        sampling + ["--set", "operation.stop_when_sampled=false"])     # the case sets it
    assert json.loads((going_on / "summary.json").read_text())["stop_reason"] == "end_time"
    a, b = rows(stopped / "samples.csv"), rows(going_on / "samples.csv")
    assert len(a) == len(b) == 3
    for ra, rb in zip(a, b):
        assert float(ra["fines_fraction"]) == pytest.approx(float(rb["fines_fraction"]), rel=1e-9)


def test_a_refused_fines_state_names_its_worst_vertex(tmp_path):
    """A fines bound no state can meet (solver.fines_volume_bound 1e-9: the interface's round-off undershoots
    of c in the air break it) fails the run at dt_min; its message names the vertex where c lies furthest
    outside [0, 1]: its c is below the bound, and it lies in the silo, where there are no grains (c ~ 0)."""
    import re
    out = tmp_path / "refused"
    proc = run_cli(["run", CASES / "silo_funnel.yaml", "--set", "time.end_time=0.5", "--set",
                    "solver.fines_volume_bound=1e-9", "--out", out] + COARSE, cwd=tmp_path, check=False)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    message = json.loads((out / "summary.json").read_text())["message"]
    found = re.search(r"the worst c (\S+) at x = \[(\S+), (\S+)\], phi (\S+)\)", message)
    assert found, message
    c, r, z, phi = (float(v) for v in found.groups())
    assert c < -1e-9 and 0 <= r <= 0.05 + 1e-12 and z >= 0 and phi < 0.5


def test_equal_mass_samples_hold_all_that_was_discharged(tmp_path):
    """equal_mass: the whole discharge in `samples` equal parts whose masses and fines add up to the
    summary's discharged masses (the fines balance's discharged side)."""
    out = silo_run(tmp_path, "silo", 5.0, ["--set", "operation.stop_fraction=0.02",
                                           "--set", "output.samples_mode=equal_mass", "--set", "output.samples=6"])
    s = json.loads((out / "summary.json").read_text())
    samples = rows(out / "samples.csv")
    assert len(samples) == 6 and {r["samples_mode"] for r in samples} == {"equal_mass"}
    assert [float(r["fraction_discharged"]) for r in samples] == pytest.approx([(i + 0.5) / 6 for i in range(6)])
    masses = [float(r["mass"]) for r in samples]
    assert sum(masses) == pytest.approx(s["granular_balance"]["discharged_mass"], rel=1e-9)
    assert max(masses) == pytest.approx(min(masses), rel=1e-9)
    fines = sum(float(r["mass"]) * float(r["fines_fraction"]) for r in samples)
    assert fines == pytest.approx(s["fines_balance"]["discharged_mass"], rel=1e-9)


STALLING = ["--set", "operation.stall_fraction=0.999999", "--set", "operation.outlet_ramp=0.2",
            "--set", "operation.stall_window=0.3",
            "--set", "time.dt_initial=0.02", "--set", "time.dt_min=0.02", "--set", "time.dt_max=0.02"]


def test_a_stalled_outflow_stops_the_run(tmp_path):
    """Once the ramp and one stall window are over, a granular outflow over the window below stall_fraction
    of the discharge rate ends the run (here the threshold is set above any outflow, so it stops at the
    first step at or past ramp + window, 0.5 s); a resumed run carries the window across the checkpoint, so it
    stops at the same step (fixed steps: the first part's end time does not cut one short)."""
    out = silo_run(tmp_path, "stall", 5.0, STALLING)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["stop_reason"] == "stalled"
    assert "stall_fraction" in s["message"] and "over the last 0.3 s" in s["message"]
    assert 0.5 - 1e-9 < s["time"] < 0.5 + 0.02 + 1e-9           # the first 0.02 s step past 0.5 s
    part = silo_run(tmp_path, "part", 0.4, STALLING)
    silo_run(tmp_path, "part", 5.0, STALLING, resume=part)
    resumed = json.loads((part / "summary.json").read_text())
    assert resumed["stop_reason"] == "stalled" and resumed["time"] == pytest.approx(s["time"], rel=1e-12)


def test_the_stall_window_averages_out_a_one_step_dip():
    """WindowedOutflow: a steady outflow of 1 with one step at 0.01 (air passing the outlet) keeps a 1 s
    mean near 1; an outflow that drops to 0.01 for good brings the mean below 0.02 once the window has
    passed the drop, and not before."""
    from granflow.discharge import WindowedOutflow
    dt, dip = 0.01, 2.0
    window = WindowedOutflow(1.0, [(0.0, 0.0)])
    volume, means = 0.0, []
    for k in range(1, 401):
        t = k * dt
        volume += dt * (0.01 if abs(t - dip) < dt / 2 else 1.0)
        window.add(t, volume)
        means.append(window.mean())
    assert means[98] is None and means[99] == pytest.approx(1.0)       # a whole window from t = 1 s
    assert min(m for m in means if m is not None) == pytest.approx(1.0 - 0.99 * dt, rel=1e-9)
    assert len(window.history) <= 1.0 / dt + 2                         # the window's steps only

    drop = WindowedOutflow(1.0, [(0.0, 0.0)])
    volume, stalled_at = 0.0, None
    for k in range(1, 401):
        t = k * dt
        volume += dt * (1.0 if t <= 2.0 + 1e-9 else 0.01)
        drop.add(t, volume)
        if stalled_at is None and drop.mean() is not None and drop.mean() < 0.02:
            stalled_at = t
    # the mean over (t - 1, t] is 0.01 + 0.99 (3 - t) while the window straddles the drop: below 0.02 at t = 2.99
    assert stalled_at == pytest.approx(2.0 + 1.0 - 0.01, abs=dt / 2)


def test_outlet_air_breakthrough_is_the_last_full_rate_step(tmp_path):
    """outlet_air_breakthrough on a written run folder: the granular volume falls at the imposed rate Q,
    with a one-step dip at 2 s (an air pocket), and at Q/2 from 6 s on; the breakthrough is the last
    full-rate step (t = 6 s), with the fraction discharged then (6 Q / V0), the steps after it and their
    wall time; a free orifice has none."""
    import yaml

    from granflow.postprocess.silo import outlet_air_breakthrough
    Q, V0, dt = 1e-5, 1e-3, 0.05
    def write_case(**operation):                  # the shipped funnel silo with these operation keys
        case = yaml.safe_load((CASES / "silo_funnel.yaml").read_text())
        case["operation"].update(operation)
        (tmp_path / "case.yaml").write_text(yaml.safe_dump(case))

    write_case(outlet_mode="rate", outlet_rate=Q, outlet_ramp=0.5)
    (tmp_path / "summary.json").write_text(json.dumps({"granular_volume": {"initial": V0}}))
    rows, volume = [], V0
    for k in range(1, 201):                       # t = 0.05 ... 10 s, 1 s of wall time per step
        t = k * dt
        rate = Q if t <= 6.0 + 1e-9 else Q / 2
        if abs(t - 2.0) < dt / 2:
            rate = 0.1 * Q
        volume -= rate * dt
        rows.append({"t": t, "dt": dt, "granular_volume": volume, "rejected_before": 1 if t > 8 else 0,
                     "wall_time": float(k)})
    with open(tmp_path / "steps.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    b = outlet_air_breakthrough(tmp_path)
    assert b["breakthrough_s"] == pytest.approx(6.0)
    # V0 - V at 6 s: 6 s at Q less the dip's 0.9 Q dt
    assert b["fraction_at_breakthrough"] == pytest.approx((6.0 * Q - 0.9 * Q * dt) / V0, rel=1e-9)
    assert b["steps_after_breakthrough"] == 80 and b["rejected_after_breakthrough"] == 40
    assert b["wall_after_breakthrough"] == pytest.approx(80.0) and b["wall_share_after_breakthrough"] == \
        pytest.approx(0.4)
    write_case(outlet_mode="free")
    assert outlet_air_breakthrough(tmp_path) == {}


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


def hopper_wall_speed_ratio(run_dir):
    """The last output's speed near the hopper's wall (the last point inside the mesh on a horizontal line
    at mid-hopper height) over its speed on the axis, read from the fields by the test's own code."""
    import math
    import matplotlib.tri as mtri
    import numpy as np
    g = load_case(run_dir / "case.yaml").scene.geometry
    a, R, angle = g.outlet_width / 2, g.diameter / 2, math.radians(g.hopper_half_angle)
    with h5py.File(run_dir / "fields.h5", "r") as h5:
        x, cells = h5["Mesh/mesh/geometry"][:, :2], h5["Mesh/mesh/topology"][:]
        last = max(h5["Function/u"].keys(), key=lambda k: float(k.replace("_", ".")))
        speed = np.linalg.norm(h5[f"Function/u/{last}"][:, :2], axis=1)
    height = (R - a) / math.tan(angle)
    r = np.linspace(0.0, a + 0.5 * height * math.tan(angle), 400)
    tri = mtri.Triangulation(x[:, 0], x[:, 1], cells)
    line = mtri.LinearTriInterpolator(tri, speed)(r, np.full_like(r, x[:, 1].min() + 0.5 * height)).compressed()
    return line[-1] / line[0]


@pytest.mark.parametrize("name,regime", [("silo_funnel", "funnel"), ("silo_mass", "mass")])
def test_flow_regime(tmp_path, name, regime):
    """At 32 % discharged (coarse meshes): in the funnel hopper (60 degrees) more than 20 % of the bed was
    stagnant at 30 % discharged and the grains at the hopper's wall move at less than 0.15 of the axis speed
    (measured: 33 % and 0.064); in the mass-flow hopper (15 degrees) none of it was (< 1 %) and the wall's
    grains move at more than 0.15 of the axis speed (measured: 0 and 0.30). The wall-to-axis ratio is read
    from the fields (hopper_wall_speed_ratio), not from the number the label is made of. The balances close
    to 1e-6 at the default Newton tolerance (measured: 6e-9 to 5e-7)."""
    out = tmp_path / name
    run_cli(["run", CASES / f"{name}.yaml", "--out", out, "--set", "time.end_time=30",
             "--set", "operation.stop_fraction=0.32"] + COARSE, cwd=tmp_path)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["fraction_discharged"] >= 0.32
    stagnant, ratio = s["stagnant_fraction"]["0.3"], hopper_wall_speed_ratio(out)
    print(name, stagnant, ratio)
    if regime == "funnel":
        assert stagnant > 0.2 and ratio < 0.15
    else:
        assert stagnant < 0.01 and ratio > 0.15
    assert s["flow_regime"] == regime
    assert abs(s["granular_balance"]["relative_error"]) < 1e-6
    assert abs(s["fines_balance"]["relative_error"]) < 1e-6
    assert (out / "plots" / "outlet.png").is_file()


def test_compare_nrmse(tmp_path):
    """NRMSE against points made from the run's own samples, scaled by 1.1 at the same abscissae:
    RMSE = 0.1 rms(model), mean(data) = 1.1 mean(model). The data file names its source in its header."""
    import numpy as np

    out = silo_run(tmp_path, "silo", 5.0, ["--set", "operation.stop_fraction=0.04",
                                           "--set", "output.sample_volume=5e-6"])
    samples = rows(out / "samples.csv")
    x = np.array([float(r["fraction_discharged"]) for r in samples])
    y = np.array([float(r["normalized_fines_fraction"]) for r in samples])
    data = tmp_path / "points.csv"
    data.write_text("# source: synthetic test points, 1.1 x this run's own samples (not measurements)\n"
                    "fraction_discharged,normalized_fines_fraction\n"
                    + "".join(f"{a},{1.1 * b}\n" for a, b in zip(x, y)))
    proc = run_cli(["compare", out, data], cwd=tmp_path)
    result = json.loads(proc.stdout[proc.stdout.index("{"):])
    expect = 0.1 * np.sqrt(np.mean(y ** 2)) / (1.1 * np.mean(y))
    assert result["nrmse"] == pytest.approx(expect, rel=1e-9) and result["points"] == len(x)
    assert result["points_used"] == len(x)
    # points beyond the model's last sample are not compared (nor extended to): same NRMSE, counted outside
    wider = tmp_path / "wider.csv"
    wider.write_text(data.read_text() + f"{x[-1] + 0.1},5.0\n{x[-1] + 0.2},5.0\n")
    result = json.loads(run_cli(["compare", out, wider], cwd=tmp_path).stdout)
    assert result["nrmse"] == pytest.approx(expect, rel=1e-9)
    assert (result["points"], result["points_used"], result["points_outside_model"]) == (len(x) + 2, len(x), 2)
    apart = tmp_path / "apart.csv"
    apart.write_text("# source: synthetic, beyond the run\nfraction_discharged,normalized_fines_fraction\n"
                     f"{x[-1] + 0.1},1.0\n{x[-1] + 0.2},1.0\n")
    bad = run_cli(["compare", out, apart], cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "do not overlap" in bad.stderr
    unnamed = tmp_path / "unnamed.csv"
    unnamed.write_text("fraction_discharged,normalized_fines_fraction\n0.1,1.0\n")
    bad = run_cli(["compare", out, unnamed], cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "source" in bad.stderr


@pytest.mark.slow
def test_fit_recovers_a_known_constant(tmp_path):
    """granflow fit on a synthetic outlet curve made by the same case at K = 2 recovers K within 2 %
    (the issue's bar; the search stops at 0.5 % of the interval [1, 4], 0.75 % of K) and writes fit.json and
    plots/fit.png. Bad input (a key that is not a number) exits 2 before any run."""
    short = ["--set", "operation.stop_fraction=0.1", "--set", "output.samples_mode=equal_mass",
             "--set", "output.samples=6", "--set", "physics.segregation_params.percolation.law=thesis_linear",
             "--set", "time.end_time=30"]
    ref = silo_run(tmp_path, "ref", 30.0, short[:-2] + ["--set", "physics.segregation_params.percolation.K=2.0"])
    samples = rows(ref / "samples.csv")
    data = tmp_path / "curve.csv"
    data.write_text("# source: synthetic, this case's own run at K = 2 (not measurements)\n"
                    "fraction_discharged,normalized_fines_fraction\n"
                    + "".join(f"{r['fraction_discharged']},{r['normalized_fines_fraction']}\n" for r in samples))
    fit_args = ["fit", CASES / "silo_funnel.yaml", data, "--param", "physics.segregation_params.percolation.K",
                "--bounds", "1,4", "--out", tmp_path / "fit"] + COARSE[:-1] + short
    proc = run_cli(fit_args, cwd=tmp_path)
    result = json.loads((tmp_path / "fit" / "fit.json").read_text())
    assert abs(result["value"] - 2.0) / 2.0 < 0.02, result["value"]
    assert result["nrmse"] < 0.01 and len(result["trials"]) == result["cost"]["runs"] <= 20 and result["complete"]
    assert result["converged"] and proc.stdout.splitlines()[-1].startswith("granflow fit: converged")
    assert all(t["points_used"] == len(samples) for t in result["trials"])
    assert (tmp_path / "fit" / "plots" / "fit.png").is_file()
    assert f"{result['value']:.4g}" in proc.stdout.splitlines()[-1]
    bad = run_cli(["fit", CASES / "silo_funnel.yaml", data, "--param", "physics.segregation_params.percolation.law"],
                  cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "calibrates a number" in bad.stderr and not (tmp_path / "runs").exists()


FIT_SHORT = ["--set", "operation.stop_fraction=0.1", "--set", "output.samples_mode=equal_mass",
             "--set", "output.samples=6", "--set", "physics.segregation_params.percolation.law=thesis_linear"]


def _curve(tmp_path):
    data = tmp_path / "curve.csv"
    data.write_text("# source: synthetic (a made-up rise, not measurements)\n"
                    "fraction_discharged,normalized_fines_fraction\n0.03,1.0\n0.05,1.05\n0.07,1.1\n0.09,1.15\n")
    return data


def test_fit_refuses_a_constant_its_law_does_not_read_and_bounds_it_cannot_resolve(tmp_path):
    """K under thesis_K_of_omega would run the same case at every trial: refused before any run, naming the
    laws that read K; so are bounds whose resolution xtol (HI - LO) exceeds their lower end."""
    data = _curve(tmp_path)
    base = ["fit", CASES / "silo_funnel.yaml", data, "--out", tmp_path / "fit"] + COARSE[:-1]
    proc = run_cli(base + ["--param", "physics.segregation_params.percolation.K"], cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "'thesis_K_of_omega'" in proc.stderr and "read by thesis_linear, thesis_power" in proc.stderr
    proc = run_cli(base + ["--param", "physics.segregation_params.percolation.K_S", "--bounds", "1e-300,1e300"],
                   cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "--bounds" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert not (tmp_path / "fit").exists()


@pytest.mark.slow
def test_fit_stops_at_sigterm_and_the_same_command_continues_it(tmp_path):
    """SIGTERM during the second trial: that trial ends at its step with a checkpoint, the fit exits 143 with
    fit.json marked incomplete; the same command replays trial 1, resumes trial 2 and goes on. A search
    stopped by --max-trials exits 1, says it did not converge, and equals an uninterrupted fit trial for trial."""
    import signal
    import subprocess
    import time

    from conftest import GRANFLOW

    data = _curve(tmp_path)
    fit = ["fit", CASES / "silo_funnel.yaml", data, "--param", "physics.segregation_params.percolation.K",
           "--bounds", "1,4", "--max-trials", "3"] + COARSE[:-1] + FIT_SHORT
    straight = run_cli(fit + ["--out", tmp_path / "straight"], cwd=tmp_path, check=False)
    assert straight.returncode == 1 and "not converged" in straight.stdout.splitlines()[-1], straight.stdout
    whole = json.loads((tmp_path / "straight" / "fit.json").read_text())
    assert whole["complete"] and not whole["converged"] and len(whole["trials"]) == 3

    out = tmp_path / "stopped"
    cmd = GRANFLOW + [str(a) for a in fit + ["--out", out]]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline:
        steps = out / "trial_02" / "steps.csv"
        if steps.is_file() and len(steps.read_text().splitlines()) > 3:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stdout + stderr
    assert "Traceback" not in stderr and "interrupted by SIGTERM during trial 2" in stdout.splitlines()[-1], stdout
    stopped = json.loads((out / "fit.json").read_text())
    assert not stopped["complete"] and [t["status"] for t in stopped["trials"]] == ["completed", "interrupted"]

    again = run_cli(fit + ["--out", out], cwd=tmp_path, check=False)
    assert again.returncode == 1, again.stdout + again.stderr
    assert "trial 1" in again.stdout and "from" in again.stdout.splitlines()[0]          # replayed, not rerun
    assert "resumed from" in (out / "trial_02" / "run.log").read_text()
    result = json.loads((out / "fit.json").read_text())
    assert [t["value"] for t in result["trials"]] == [t["value"] for t in whole["trials"]]
    for mine, theirs in zip(result["trials"], whole["trials"]):
        assert mine["nrmse"] == pytest.approx(theirs["nrmse"], rel=1e-9, abs=1e-12)
    moved = run_cli(fit + ["--set", "material.density=2000", "--out", out], cwd=tmp_path, check=False)
    assert moved.returncode == 2 and "other inputs" in moved.stderr, moved.stderr
