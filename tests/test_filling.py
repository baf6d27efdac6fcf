"""A silo's stages (operation.stages: fill, rest, discharge): the case's refusals, the schedule, and a
coarse run that fills an empty silo from its feed, rests and discharges, whose granular and fines masses
balance against the feed and then against the outlet log."""
import json
import math

import pytest

from conftest import CASES, run_cli
from granflow.case import CaseError, load_case
from granflow.geometry import scene_outline
from granflow.physics.feed import fill_volume
from granflow.stages import schedule
from granflow.output.table import read_rows

FILL = ["operation.stages=[fill, rest, discharge]", "operation.fill_rate=2e-5", "operation.fill_width=0.012"]


@pytest.mark.parametrize("overrides,key,words", [
    (["operation.stages=[discharge, fill]"], "operation.stages", ["order"]),
    (["operation.stages=[fill, fill]"], "operation.stages", ["once"]),
    (["operation.stages=[]"], "operation.stages", ["one or more"]),
    (["operation.stages=[fill]", "operation.fill_width=0.01"], "operation.fill_rate", ["required"]),
    (["operation.stages=[fill]", "operation.fill_rate=1e-5"], "operation.fill_width", ["required"]),
    (FILL[:2] + ["operation.fill_width=0.2"], "operation.fill_width", ["smaller than the diameter"]),
    (["operation.fill_rate=1e-5"], "operation.fill_rate", ["fill stage"]),
    (FILL + ["operation.fill_centre=0.01"], "operation.fill_centre", ["axis"]),
])
def test_stage_keys_are_checked(overrides, key, words):
    with pytest.raises(CaseError) as err:
        load_case(CASES / "silo_funnel.yaml", overrides)
    assert err.value.path == key, err.value
    assert all(w in str(err.value) for w in words), str(err.value)


def test_tumblers_take_no_stages():
    with pytest.raises(CaseError) as err:
        load_case(CASES / "drum.yaml", ["operation.stages=[rest, discharge]"])
    assert err.value.path == "operation.stages"


def test_planar_feed_must_lie_inside_the_silo():
    with pytest.raises(CaseError) as err:
        load_case(CASES / "dem_silo_flat.yaml", FILL + ["operation.fill_centre=0.045"])
    assert err.value.path == "operation.fill_width" and "inside" in str(err.value)


def test_schedule_fills_the_bed_of_the_fill_level():
    """The fill lasts the bed's volume below the fill level over the feed rate (axisymmetric: Pappus's
    volume of the outline), then the rest; a step ending on a stage's end belongs to it."""
    case = load_case(CASES / "silo_funnel.yaml", FILL + ["operation.rest_time=0.5"])
    outline = scene_outline(case)
    s = schedule(case, fill_volume(case, outline))
    t_fill = outline.fill_volume() / 2e-5
    assert fill_volume(case, outline) == outline.fill_volume()
    assert s.ends[0] == pytest.approx(t_fill, rel=1e-12) and s.ends[1] == pytest.approx(t_fill + 0.5, rel=1e-12)
    assert s.stage_at(0.5 * t_fill) == "fill" and s.stage_at(t_fill) == "fill"
    assert s.stage_at(t_fill * (1 + 1e-6)) == "rest" and s.stage_at(t_fill + 0.6) == "discharge"
    assert s.next_end(0.0) == s.ends[0] and s.next_end(t_fill) == s.ends[1] and math.isinf(s.next_end(t_fill + 1))
    assert case.bed_omega == case.operation.fill_omega == case.physics.segregation_params.omega0


FILLED_SILO = """
scene:
  family: silo
  regime: funnel
  axisymmetric: false
  geometry: {diameter: 0.1, cylinder_height: 0.08, hopper_half_angle: 60, outlet_width: 0.012, fill_level: 0.035}
  mesh: {size: 0.006, outlet_size: 0.003}
material: {density: 1500.0, diameter: 1.0e-3, fine_diameter: 0.7e-3, coarse_diameter: 1.4e-3, air_viscosity: 1.0e-3}
physics:
  rheology: {law: nonlocal_fluidity}
  segregation: true
operation:
  stages: [fill, rest, discharge]
  fill_rate: 5.0e-5
  fill_width: 0.012
  fill_omega: 0.3
  rest_time: 0.2
  outlet_mode: free
  planar_depth: 0.01
time: {end_time: END}
output: {interval: 0.1, samples_mode: equal_mass, samples: 6}
"""


@pytest.mark.slow
def test_fill_rest_discharge_end_to_end(tmp_path):
    """An empty planar silo filled from its feed, at rest, then discharged through its free orifice: every
    stage in steps.csv and summary.json, a step ending on each stage's end, the feed's granular and fines
    masses in the silo at the end of the fill (to the solver's tolerance, as the discharge balances), the
    rest keeping them (outlet closed), the discharge's balance against the bed at the opening, samples
    normalised by the feed's fines fraction, and heap.json measured at the opening."""
    probe = tmp_path / "probe.yaml"
    probe.write_text(FILLED_SILO.replace("END", "1.0"))
    case = load_case(probe)
    s = schedule(case, fill_volume(case, scene_outline(case)))
    t_fill, t_open = s.ends[0], s.ends[1]
    path = tmp_path / "filled.yaml"
    path.write_text(FILLED_SILO.replace("END", f"{t_open + 0.3:.6f}"))
    run_cli(["run", path, "--out", tmp_path / "run", "--quiet"], cwd=tmp_path)
    run = tmp_path / "run"
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "completed", summary["message"]
    steps = read_rows(run / "steps.csv")
    stages = [r["stage"] for r in steps]
    assert stages == sorted(stages, key=["fill", "rest", "discharge"].index) and set(stages) == {"fill", "rest", "discharge"}
    times = [float(r["t"]) for r in steps]
    for end in (t_fill, t_open):
        assert min(abs(t - end) for t in times) < 1e-9 * end
    assert [r["name"] for r in summary["stages"]] == ["fill", "rest", "discharge"]
    assert all(r["steps"] > 0 for r in summary["stages"])
    fill = summary["fill"]
    assert abs(fill["granular_balance"]["relative_error"]) < 1e-5
    assert abs(fill["fines_balance"]["relative_error"]) < 1e-5
    # the feed rate integrated by the BDF balance: Q t_fill up to the start-up and step-size changes, O(dt/t)
    assert fill["fed_mass"] == pytest.approx(1500.0 * 5e-5 * t_fill, rel=1e-2)
    assert fill["fed_fines_mass"] == pytest.approx(0.3 * fill["fed_mass"], rel=1e-12)
    balance = summary["granular_balance"]
    assert abs(balance["relative_error"]) < 1e-5 and abs(summary["fines_balance"]["relative_error"]) < 1e-5
    assert balance["initial_mass"] == pytest.approx(fill["granular_balance"]["inside_mass"], rel=1e-5)
    assert balance["discharged_mass"] > 0
    sample = read_rows(run / "samples.csv")[0]
    assert float(sample["normalized_fines_fraction"]) == pytest.approx(float(sample["fines_fraction"]) / 0.3, rel=1e-12)
    heap = json.loads((run / "heap.json").read_text())
    assert heap["t"] == pytest.approx(t_open, abs=1e-9) and math.isfinite(heap["angle_mean_deg"])
