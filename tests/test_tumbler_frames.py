"""A circular drum solved in the lab frame (operation.frame lab: gravity fixed, the wall turning at
Omega x x) against the same drum in its own frame (gravity turning, the walls at rest), end to end: the
lab-frame measures of the report agree while the bed is lifted from rest (coarse mesh) and once it rolls
after its first avalanche (slow).

The two differ by what the tumbler frame leaves out (its Coriolis and centrifugal forces, off in the shipped
cases: 2 omega U/g ~ 0.6 % and Fr = 9e-4 of gravity here) and by the discretisation (the level set crosses
the mesh in the tumbler frame and stands on it in the lab frame). The tolerances are set from that before
measuring: the surface angle within 1 degree, the passive bed's departure from rigid rotation within 0.02.
While rolling, the slump cycle's phase differs between the frames, so the measures are averaged over a
window of the rolling state, and the surface speed, which swings by +-25 % over a slump, within 20 %.
On the 15 mm mesh the lab frame's bed, once flowing, rolls at 23 degrees against the tumbler frame's 33
(measured): the rolling comparison runs on the 10 mm mesh, where the two agree."""

import pytest

from conftest import CASES, run_cli
from granflow.output.table import read_rows

END = 1.5                  # s: the drum has turned 26 degrees, before the first avalanche
DT = 0.01
COARSE = ["--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
          "--set", "physics.rheology.theta_initial=1.2",
          "--set", f"time.dt_initial={DT}", "--set", f"time.dt_min={DT}", "--set", f"time.dt_max={DT}",
          "--set", "output.interval=0.25", "--set", f"time.end_time={END}", "--quiet"]


def report_rows(tmp_path, frame, options=COARSE):
    """The tumbler report's rows (tumbler.csv, written after the run) of the drum in `frame`."""
    out = tmp_path / frame
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", f"operation.frame={frame}"] + options, cwd=tmp_path)
    return read_rows(out / "tumbler.csv")


def last_report_row(tmp_path, frame):
    return report_rows(tmp_path, frame)[-1]


def test_lab_frame_drum_agrees_with_the_tumbler_frame_while_lifted(tmp_path):
    a, b = (last_report_row(tmp_path, frame) for frame in ("tumbler", "lab"))
    assert abs(float(a["t"]) - END) < 1e-9 and abs(float(b["t"]) - END) < 1e-9
    assert abs(float(a["angle_deg"]) - float(b["angle_deg"])) < 1.0, (a["angle_deg"], b["angle_deg"])
    assert abs(float(a["passive_departure"]) - float(b["passive_departure"])) < 0.02, \
        (a["passive_departure"], b["passive_departure"])


@pytest.mark.slow
def test_lab_frame_drum_agrees_with_the_tumbler_frame_while_rolling(tmp_path):
    """10 mm mesh, 10 s: the first avalanche near 4.5 s, then rolling; the means over t in [8.5, 10] s
    (measured: angles 31.6 and 30.8 degrees, surface speeds 0.074 and 0.070 m/s)."""
    options = ["--set", "scene.mesh.size=0.01", "--set", "scene.mesh.surface_size=null",
               "--set", "physics.rheology.theta_initial=1.2", "--set", "output.interval=0.25",
               "--set", "time.end_time=10", "--quiet"]
    means = {}
    for frame in ("tumbler", "lab"):
        rows = [r for r in report_rows(tmp_path, frame, options) if float(r["t"]) >= 8.5 - 1e-9]
        assert len(rows) >= 6
        means[frame] = {k: sum(float(r[k]) for r in rows) / len(rows)
                        for k in ("dynamic_angle", "surface_speed", "passive_departure")}
    print(means)
    a, b = means["tumbler"], means["lab"]
    assert abs(a["dynamic_angle"] - b["dynamic_angle"]) < 1.0
    assert abs(a["passive_departure"] - b["passive_departure"]) < 0.02
    assert abs(a["surface_speed"] / b["surface_speed"] - 1) < 0.2
