"""`granflow run` end to end on a coarse drum: outputs, restart, serial against mpirun -n 2."""
import json
import math

import h5py
import numpy as np
import pytest

from conftest import CASES, assert_headers_name_units, run_cli

from granflow.case import load_case
from granflow.output.table import read_rows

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


def relative_difference(a, b):
    """max |a - b| / max |a| of two last_fields entries, matched by vertex coordinate."""
    x = np.array([a[k] for k in a])
    y = np.array([b[k] for k in a])
    return np.max(np.abs(x - y)) / np.max(np.abs(x))


def test_run_outputs(tmp_path, monkeypatch):
    out = drum_run(tmp_path, "run", 0.1)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps"] == 10
    assert summary["blocks"] == ["flow", "temperature", "interface"]
    assert abs(summary["granular_volume"]["relative_error"]) < 1e-10
    assert summary["dofs"] > 0 and summary["cells"] > 0 and summary["ranks"] == 1
    machine = summary["machine"]
    assert 0 < summary["cpu_time"] and machine["cpus"] >= 1 and machine["load_average_end"] >= 0 and machine["cpu"]
    assert summary["warnings"] == []
    assert (out / "case.yaml").is_file() and (out / "steps.csv").is_file()
    assert_headers_name_units(out)
    fields = last_fields(out)
    assert set(fields) == {"u", "u_lab", "p", "theta", "phi", "eta", "shear_rate", "inertial_number"}
    for name, values in fields.items():
        assert np.all(np.isfinite(np.array(list(values.values())))), name
    # the inertial_number output is the thesis's I = |gamma_dot| d / sqrt(p+/rho_g) [3.10] with the bulk density
    # rho_g (docs/model.md), from the same vertex values of |gamma_dot| and p, to round-off
    from granflow.postprocess.fields import FieldSeries
    series = FieldSeries(out)
    last = series.at(len(series.times) - 1)
    case = load_case(out / "case.yaml")
    rho_g, d = case.material.density, case.material.diameter
    p_s = rho_g * case.physics.gravity * d                         # pressure_floor null: one grain layer's weight
    p_plus = 0.5 * (last["p"] + np.sqrt(last["p"] ** 2 + p_s ** 2))
    expected = last["shear_rate"] * d / np.sqrt(p_plus / rho_g)
    assert np.max(np.abs(last["inertial_number"] - expected)) <= 1e-12 * np.max(expected)
    # the bed, turned 1.7 degrees from rest, is hydrostatic: along the vertical through the axis, more than
    # 5 mm below the surface, -dp/dy = rho_g g within 2 % (the rotation's accelerations are Fr = 9e-4 of g;
    # measured 0.34 %)
    import matplotlib.tri as mtri
    tri = mtri.Triangulation(series.x[:, 0], series.x[:, 1], series.cells)
    y = np.linspace(-0.999 * case.scene.geometry.diameter / 2, 0.0, 500)
    p_line, phi_line = (mtri.LinearTriInterpolator(tri, last[f])(np.zeros_like(y), y).filled(np.nan)
                        for f in ("p", "phi"))
    bed = (phi_line > 0.99) & (y < y[np.argmax(phi_line < 0.5)] - 0.005)
    assert bed.sum() > 100
    slope = np.polyfit(y[bed], p_line[bed], 1)[0]
    assert -slope == pytest.approx(rho_g * case.physics.gravity, rel=0.02)
    # every plot of the tumbler report labels both axes (with units where a quantity has one)
    from granflow.postprocess import plots
    from granflow.postprocess.report import tumbler_report
    saved = {}
    real_save = plots.save
    monkeypatch.setattr(plots, "save", lambda fig, folder, name, **kw: (
        saved.__setitem__(name, [(a.get_xlabel(), a.get_ylabel()) for a in fig.axes if a.get_label() != "<colorbar>"]),
        real_save(fig, folder, name, **kw))[1])
    tumbler_report(out)
    assert {"tumbler.png", "profiles_0.10.png", "velocity_0.10.png"} <= set(saved), saved
    for name, labels in saved.items():
        assert all(x and y for x, y in labels), (name, labels)


@pytest.mark.parametrize("element", ["taylor_hood", "equal_order"])
def test_restart_matches_uninterrupted(tmp_path, element):
    """equal_order: the resumed run rebuilds the stabilisation's projection from the checkpoint (M1s)."""
    extra = ["--set", f"solver.flow_element={element}"]
    straight = drum_run(tmp_path, "straight", 0.2, extra=extra)
    part = drum_run(tmp_path, "part", 0.1, extra=extra)
    run_cli(["run", CASES / "drum.yaml", "--resume", part, "--set", "time.end_time=0.2"] + COARSE_DRUM + extra,
            cwd=tmp_path)
    a = np.load(straight / "checkpoint" / "rank0.npz")["w_n"]
    b = np.load(part / "checkpoint" / "rank0.npz")["w_n"]
    assert json.loads((part / "summary.json").read_text())["steps"] == 20
    assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(a))


@pytest.mark.mpi
@pytest.mark.parametrize("element", ["taylor_hood", "equal_order"])
def test_serial_and_two_ranks_agree(tmp_path, element):
    """equal_order also projects the pressure's gradient across the ranks' shared vertices (M1s). Under
    mpirun the progress is whole lines, never rewritten with carriage returns (Open MPI gives the ranks a
    pty even when its own output is a pipe, as here)."""
    extra = ["--set", f"solver.flow_element={element}"]
    serial = last_fields(drum_run(tmp_path, "serial", 0.2, extra=extra))
    folder = tmp_path / "parallel"
    args = [a for a in COARSE_DRUM if a != "--quiet"] + extra
    proc = run_cli(["run", CASES / "drum.yaml", "--out", folder, "--set", "time.end_time=0.2"] + args, cwd=tmp_path,
                   ranks=2, binary=True)
    assert b"\r" not in proc.stdout and b"\nt = " in proc.stdout, proc.stdout.decode()
    parallel = last_fields(folder)
    assert json.loads((tmp_path / "parallel" / "summary.json").read_text())["ranks"] == 2
    for name in ("u", "p", "theta", "phi"):
        assert set(serial[name]) == set(parallel[name]), name
        difference = relative_difference(serial[name], parallel[name])
        assert difference <= 1e-8, (name, difference)


@pytest.mark.mpi
def test_error_controlled_steps_agree_on_two_ranks(tmp_path):
    """time.error_tolerance reduces its estimate over the ranks: serial and 2 ranks take the same steps,
    estimate the same errors and end in the same state."""
    extra = ["--set", "time.dt_max=0.05", "--set", "time.dt_min=1e-5", "--set", "time.error_tolerance=1e-3"]
    runs = [drum_run(tmp_path, name, 0.2, ranks=r, extra=extra) for name, r in (("serial", 1), ("parallel", 2))]
    logs = []
    for out in runs:
        logs.append([(float(r["dt"]), float(r["local_error"]) if r["local_error"] else None)
                     for r in read_rows(out / "steps.csv")])
    assert len(logs[0]) == len(logs[1]) and len(logs[0]) > 3
    assert any(e is not None for _, e in logs[0])
    for (dt_a, e_a), (dt_b, e_b) in zip(*logs):
        assert abs(dt_a - dt_b) <= 1e-9 * dt_a
        assert (e_a is None) == (e_b is None) and (e_a is None or abs(e_a - e_b) <= 1e-6 * e_a)
    serial, parallel = last_fields(runs[0]), last_fields(runs[1])
    for name in ("u", "p", "theta", "phi"):
        assert relative_difference(serial[name], parallel[name]) <= 1e-8, name


def lab_frame_line(run_dir, omega):
    """At every output, read here from the XDMF's HDF5 files without the report's code: the dynamic angle
    (from the vertical, of the line from the axis to the centroid of the bed, the cells whose mean phi
    exceeds 1/2: the DEM's measure) and
    the net volume flux across that line, int phi u_lab.t ds from the axis to the wall, over the upward flux
    of rigid rotation below the surface, omega (R^2 - c^2)/2 (c: the surface's distance from the axis)."""
    import matplotlib.tri as mtri
    R = load_case(run_dir / "case.yaml").scene.geometry.diameter / 2
    with h5py.File(run_dir / "fields.h5", "r") as h5, h5py.File(run_dir / "fields_lab.h5", "r") as lab:
        cells = h5["Mesh/mesh/topology"][:]
        keys = sorted(h5["Function/phi"].keys(), key=lambda k: float(k.replace("_", ".")))
        for i, key in enumerate(keys):
            x, u = lab[f"geometry/{i}"][:, :2], lab[f"u_lab/{i}"][:, :2]
            phi = h5[f"Function/phi/{key}"][:, 0]
            a = x[cells]
            area = 0.5 * np.abs(np.cross(a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]))
            weight = area * (phi[cells].mean(axis=1) > 0.5)
            e = weight @ a.mean(axis=1) / weight.sum()
            e /= np.linalg.norm(e)
            s = np.linspace(0.0, 0.999 * R, 4001)
            tri = mtri.Triangulation(x[:, 0], x[:, 1], cells)
            at = [mtri.LinearTriInterpolator(tri, f)(s * e[0], s * e[1]).filled(np.nan)
                  for f in (u[:, 0], u[:, 1], phi)]
            ut, ph = at[1] * e[0] - at[0] * e[1], at[2]         # the component across the line, down-slope > 0
            c = s[np.argmax(ph > 0.5)]
            yield (float(key.replace("_", ".")), math.degrees(math.atan2(abs(e[0]), -e[1])),
                   np.trapz(np.nan_to_num(ph * ut), s) / (omega * (R ** 2 - c ** 2) / 2))


def test_drum_yields_and_flows_down_slope(tmp_path):
    """Coarse drum at 0.3 rad/s, 5.5 s: the bed is lifted, yields in a first avalanche near 4 s and then
    flows. Checked from the fields by the test's own reading (lab_frame_line): the angle rises while the bed
    is lifted and falls by more than 10 degrees in the avalanche; the report's dynamic angle is that angle
    (to 0.01 degree); in the lab frame the
    surface velocity then points down-slope at 0.2, 0.5 and 0.8 L with its zero inside the bed. The
    report's mid-chord depth and its averages are tumbler.csv's."""
    from granflow.postprocess.fields import FieldSeries
    from granflow.postprocess.tumbler import surface_measures

    out = tmp_path / "drum"
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "time.end_time=5.5",
             "--set", "scene.mesh.size=0.01", "--set", "scene.mesh.surface_size=null",
             "--set", "physics.rheology.theta_initial=1.2", "--set", "output.interval=0.5"], cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["newton_iterations_per_step"]["mean"] <= 4
    line = list(lab_frame_line(out, 0.3))
    angles = [angle for _, angle, _ in line]
    peak = int(np.argmax(angles))
    print([(round(t, 2), round(a, 2), round(f, 3)) for t, a, f in line])
    assert all(b > a for a, b in zip(angles[1:peak], angles[2:peak + 1]))      # lifted
    assert 3.0 < line[peak][0] < 5.0 and angles[peak] - min(angles[peak:]) > 10.0   # the first avalanche
    rows = read_rows(out / "tumbler.csv")
    for (t, angle, _), row in zip(line, rows):
        assert float(row["t"]) == pytest.approx(t, abs=1e-9)
        assert float(row["dynamic_angle"]) == pytest.approx(angle, abs=0.01), t
    series = FieldSeries(out)
    m = surface_measures(series.x, series.cells, series.at(len(series.times) - 1), series.times[-1], 0.3)
    for prof in m["profiles"]:
        assert prof["surface_velocity"] > 0, prof["fraction"]                 # down-slope
        assert prof["active_depth"] is not None and 0 < prof["active_depth"] < prof["bed_depth"]
    # the tumbler report, written at the end of the run
    report = json.loads((out / "report.json").read_text())["averages"]
    assert 0 < report["active_fraction"] < 1 and report["mixing_potential"] > 0
    # the report's mid-chord depth: its last output's is the one measured above from the fields, and its
    # average is the mean over the window (the last two revolutions, here the whole run) of tumbler.csv
    d = load_case(out / "case.yaml").material.diameter
    mid = next(p for p in m["profiles"] if p["fraction"] == 0.5)
    assert float(rows[-1]["h_0.5L"]) == pytest.approx(mid["active_depth"], rel=1e-9)
    defined = [float(r["h_over_d_0.5L"]) for r in rows if not math.isnan(float(r["h_over_d_0.5L"]))]
    assert report["h_over_d_0.5L"] == pytest.approx(sum(defined) / len(defined), rel=1e-9)
    assert float(rows[-1]["h_over_d_0.5L"]) == pytest.approx(mid["active_depth"] / d, rel=1e-9)
    assert (out / "profiles.csv").is_file() and (out / "plots" / "tumbler.png").is_file()


@pytest.mark.slow
def test_the_rolling_drum_carries_back_what_the_wall_lifts(tmp_path):
    """The same drum to 12 s, rolling after its first avalanche: over t >= 8.5 s (four slump periods after
    it) the flowing layer returns the volume the rigidly turning bed lifts across the centroid line, the
    time-averaged net flux below 0.1 of the rigid flux (steady rolling: 0; the slumps swing it by +-0.17);
    its angle stands between the friction angle atan(mu) (Coulomb: a surface that flows is not below it)
    and the angle at which the bed first yielded."""
    out = tmp_path / "drum"
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "time.end_time=12",
             "--set", "scene.mesh.size=0.01", "--set", "scene.mesh.surface_size=null",
             "--set", "physics.rheology.theta_initial=1.2", "--set", "output.interval=0.5"], cwd=tmp_path)
    line = list(lab_frame_line(out, 0.3))
    rolling = [(angle, flux) for t, angle, flux in line if t >= 8.5]
    print([(round(t, 2), round(a, 2), round(f, 3)) for t, a, f in line])
    assert len(rolling) >= 7
    assert abs(np.mean([flux for _, flux in rolling])) < 0.1
    mu = load_case(out / "case.yaml").material.friction
    assert math.degrees(math.atan(mu)) < np.mean([angle for angle, _ in rolling]) < max(a for _, a, _ in line)


def test_tumbler_report_compares_a_profile_data_file(tmp_path):
    """A profile CSV named by output.data is checked before the run (columns, source line) and compared in
    the report at its chord fraction. The file here is synthetic (a mechanism test, not a measurement)."""
    data = tmp_path / "profile.csv"
    data.write_text("# synthetic profile for a test, not a measurement\nfraction,depth,u_parallel\n"
                    "0.62,0.0,0.01\n0.62,0.01,0.0\n0.62,0.02,-0.005\n")
    out = drum_run(tmp_path, "ding_like", 0.1, extra=["--set", f"output.data={data}",
                                                      "--set", "output.profile_fractions=[0.5, 0.62]"])
    report = json.loads((out / "report.json").read_text())
    comparison = report["data_comparison"][0]
    assert comparison["fraction"] == 0.62 and comparison["points"] == 3
    assert np.isfinite(comparison["nrmse"]) and comparison["source"].startswith("synthetic")
    assert (out / "plots" / "profile_data.png").is_file()
    assert "h_0.62L" in report["averages"]
    bad = tmp_path / "bad.csv"
    bad.write_text("# synthetic\nfraction,depth\n0.62,0.0\n")
    proc = run_cli(["check", CASES / "drum.yaml", "--set", f"output.data={bad}"], cwd=tmp_path, check=False)
    assert proc.returncode == 2 and "output.data" in proc.stderr and "u_parallel" in proc.stderr


def test_a_runaway_is_rejected_by_its_acceleration_and_the_checkpoint_is_before_it(tmp_path):
    """solver.max_acceleration: a converged step whose largest speed rises faster is rejected; at a fixed
    dt the run stops at once, its checkpoint the last state below the bound. The first step from rest is
    exempt (a start may jump to an imposed speed): the coarse drum's first step on Taylor-Hood rises at
    ~0.4 m/s^2 (its second at ~0.07), so with a bound of 0.05 m/s^2 the first step is kept and the second
    refused. (On the drum case's equal-order element the first step rises at 0.55 m/s^2 and the next three
    slow down: no second step to refuse.)"""
    out = tmp_path / "runaway"
    proc = run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", "time.end_time=0.1",
                    "--set", "solver.max_acceleration=0.05", "--set", "solver.flow_element=taylor_hood"]
                   + COARSE_DRUM, cwd=tmp_path, check=False)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert "max_acceleration" in summary["message"] and "dt_min" in summary["message"], summary["message"]
    assert "resume with a smaller time.dt_max" in summary["message"]
    assert summary["steps"] == 1 and summary["time"] == pytest.approx(DT), summary
    assert summary["rejected_attempts"]["inadmissible"]["attempts"] == summary["rejected_steps"] == 1
    state = json.loads((out / "checkpoint" / "state.json").read_text())
    assert state["step"] == 1 and state["t"] == pytest.approx(DT)


def test_failed_run_stops_with_a_checkpoint_and_a_flagged_report(tmp_path):
    """A step that keeps failing at dt_min stops the run (exit 3) with its message and a last good
    checkpoint, writes no NaN fields, removes an earlier run's outputs from the folder, and its report
    covers the times reached and says the run failed."""
    out = drum_run(tmp_path, "run", 0.1)
    assert json.loads((out / "report.json").read_text())["run_status"] == "completed"
    proc = run_cli(["run", CASES / "drum.yaml", "--out", out, "--overwrite", "--set", "time.end_time=0.5",
                    "--set", "solver.max_speed=0.0065"] + COARSE_DRUM, cwd=tmp_path, check=False)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "dt_min" in summary["message"], summary
    assert 0.05 < summary["time"] < 0.5          # the bed passes 6.5 mm/s at ~0.22 s
    # every rejected attempt is in the tally by kind, the speed bound's among them (converged, inadmissible)
    kinds = summary["rejected_attempts"]
    assert sum(k["attempts"] for k in kinds.values()) == summary["rejected_steps"] > 0, kinds
    assert kinds["inadmissible"]["attempts"] > 0, kinds
    assert sum(k["newton_iterations"] for k in kinds.values()) <= summary["newton_iterations_total"]
    assert (out / "checkpoint" / "state.json").is_file()
    for name, values in last_fields(out).items():
        assert np.all(np.isfinite(np.array(list(values.values())))), name
    report = json.loads((out / "report.json").read_text())
    assert report["run_status"] == "failed" and report["times"][1] <= summary["time"]
    assert any("the run failed" in w for w in report["warnings"]), report["warnings"]
