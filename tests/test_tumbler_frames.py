"""A circular drum solved in the lab frame (operation.frame lab: gravity fixed, the wall turning at
Omega x x) against the same drum in its own frame (gravity turning, the walls at rest), end to end on a
coarse mesh over the start from rest: the lab-frame measures of the report agree.

The two differ by what the tumbler frame leaves out (its Coriolis and centrifugal forces, off in the shipped
cases: 2 omega U/g ~ 0.6 % and Fr = 9e-4 of gravity here) and by the discretisation (the level set crosses
the mesh in the tumbler frame and stands on it in the lab frame). The tolerances are set from that before
measuring: the surface angle within 1 degree, the passive bed's departure from rigid rotation within 0.02."""

from conftest import CASES, run_cli
from granflow.output.table import read_rows

END = 1.5                  # s: the drum has turned 26 degrees, before the first avalanche
DT = 0.01
COARSE = ["--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
          "--set", "physics.rheology.theta_initial=1.2",
          "--set", f"time.dt_initial={DT}", "--set", f"time.dt_min={DT}", "--set", f"time.dt_max={DT}",
          "--set", "output.interval=0.25", "--set", f"time.end_time={END}", "--quiet"]


def last_report_row(tmp_path, frame):
    """The tumbler report's last row (tumbler.csv, written after the run) of the coarse drum in `frame`."""
    out = tmp_path / frame
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", f"operation.frame={frame}"] + COARSE, cwd=tmp_path)
    return read_rows(out / "tumbler.csv")[-1]


def test_lab_frame_drum_agrees_with_the_tumbler_frame(tmp_path):
    a, b = (last_report_row(tmp_path, frame) for frame in ("tumbler", "lab"))
    assert abs(float(a["t"]) - END) < 1e-9 and abs(float(b["t"]) - END) < 1e-9
    assert abs(float(a["angle_deg"]) - float(b["angle_deg"])) < 1.0, (a["angle_deg"], b["angle_deg"])
    assert abs(float(a["passive_departure"]) - float(b["passive_departure"])) < 0.02, \
        (a["passive_departure"], b["passive_departure"])
