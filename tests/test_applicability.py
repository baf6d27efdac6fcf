"""Cases outside the model's range are warned of before anything is meshed (granflow/applicability.py):
a tumbler's Froude number against Mellmann's (2001) motions, a silo orifice narrow enough to jam."""
import json
import math

import pytest

from conftest import CASES, run_cli

from granflow.applicability import MOTIONS, case_warnings, froude_number, tumbler_motion
from granflow.case import load_case
from granflow.geometry import scene_outline

from test_run_cli import drum_run

ALL_CASES = sorted(CASES.glob("*.yaml"))


def test_froude_number_of_the_drum_and_the_cones():
    """Omega^2 R / g with R the wall's largest radius: the drum's 0.1 m; the double cone's section, turning
    about its centre, reaches farthest at its lids' corners: 12.5 mm off its axis and, past the cylinder's
    20 mm half-length, a 45 degree cone from 80 mm down to 12.5 mm long, 87.5 mm along it."""
    drum = load_case(CASES / "drum.yaml")
    assert froude_number(drum) == pytest.approx(0.3 ** 2 * 0.1 / 9.81, rel=1e-12)   # scenes.md: 9e-4
    sdc = load_case(CASES / "sdc.yaml")
    corner = max(math.hypot(x, y) for x, y in scene_outline(sdc).vertices)
    assert corner == pytest.approx(math.hypot(0.02 + (0.08 - 0.0125), 0.0125), rel=1e-9)
    assert froude_number(sdc) == pytest.approx(sdc.operation.rotation_speed ** 2 * corner / 9.81, rel=1e-12)


@pytest.mark.parametrize("froude, motion", [(0.0, "at rest"), (5e-5, "slumping"), (1e-4, "rolling"),
                                            (9e-4, "rolling"), (1e-2, "cascading"), (0.092, "cascading"),
                                            (0.1, "cataracting"), (0.99, "cataracting"), (1.0, "centrifuging"),
                                            (4.0, "centrifuging")])
def test_motion_names_at_the_bounds(froude, motion):
    assert tumbler_motion(froude) == motion


@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
def test_shipped_cases_lie_in_range(path):
    assert case_warnings(load_case(path)) == []


@pytest.mark.parametrize("speed, motion", [(0.0, "at rest"), (1e-9, "slumping"), (0.02, "slumping"),
                                           (3.5, "cataracting"), (-12.0, "centrifuging")])
def test_a_drum_outside_rolling_and_cascading_is_warned_of(speed, motion):
    case = load_case(CASES / "drum.yaml", [f"operation.rotation_speed={speed}"])
    (text,) = case_warnings(case)
    assert text.startswith("operation.rotation_speed") and motion in text
    assert f"{speed ** 2 * 0.1 / 9.81:.3g}" in text


def test_the_thesis_speeds_are_not_warned_of():
    """The thesis's drums ran 0.3 to 3 rad/s (Fr 9e-4 to 9e-2, section 3.2), inside the range."""
    for speed in (0.3, 1.0, 3.0):
        assert case_warnings(load_case(CASES / "drum.yaml", [f"operation.rotation_speed={speed}"])) == []
    assert MOTIONS[2] == (0.1, "cascading")


def test_a_silo_orifice_that_jams_is_warned_of(tmp_path):
    """Below 5 grain diameters (Zuriguel et al. 2005); granflow check still validates it (exit 0)."""
    narrow = ["scene.geometry.outlet_width=0.008", "operation.outlet_mode=free"]     # 0.008 / 1.7e-3 = 4.7 d
    (text,) = case_warnings(load_case(CASES / "silo_funnel.yaml", narrow))
    assert text.startswith("scene.geometry.outlet_width") and "4.71 grain diameters" in text
    proc = run_cli(["check", CASES / "silo_funnel.yaml"] + [a for kv in narrow for a in ("--set", kv)],
                   cwd=tmp_path)
    assert proc.returncode == 0 and "granflow: warning:" in proc.stderr and "Zuriguel" in proc.stderr
    assert case_warnings(load_case(CASES / "silo_funnel.yaml", ["scene.geometry.outlet_width=0.0086"])) == []


def test_a_run_keeps_its_warning(tmp_path):
    """A slumping drum runs (a warning does not stop it); the warning is on stderr even with --quiet, in
    summary.json and in report.json, which names the motion."""
    out = drum_run(tmp_path, "slow", 0.05, extra=["--set", "operation.rotation_speed=0.02"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    (text,) = summary["warnings"]
    assert "slumping" in text and "slumping" in (out / "run.log").read_text()
    report = json.loads((out / "report.json").read_text())
    assert report["motion"] == "slumping" and report["froude_number"] == pytest.approx(0.02 ** 2 * 0.1 / 9.81)
    assert text in report["warnings"]
