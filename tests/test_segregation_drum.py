"""End to end: the drum with segregation, d_c/d_f = 2, omega0 = 0.2, one revolution at 0.3 rad/s on a
coarse mesh. The fines volume is conserved, omega stays in [0, 1] in the bed, the layer below the free
surface loses fines and the core of the bed gains them (the radial core)."""
import json
import math

import pytest

from granflow.postprocess.fields import FieldSeries
from granflow.postprocess.segregation import radial_core

from conftest import CASES, run_cli

OMEGA0 = 0.2


@pytest.mark.slow
def test_drum_develops_a_radial_core(tmp_path):
    """After one revolution the band below the surface has lost more than 5 % of its fines and the core has
    gained more than 2 % (measured on this mesh: 11 % and 3.9 %, a margin of 2; with the percolation velocity's
    sign flipped the core loses fines and the test fails), while the bed's mean stays omega0."""
    out = tmp_path / "drum_seg"
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet",
             "--set", f"time.end_time={2 * math.pi / 0.3}", "--set", "scene.mesh.size=0.01",
             "--set", "physics.segregation=true", "--set", "material.fine_diameter=0.45e-3",
             "--set", "material.coarse_diameter=0.9e-3", "--set", f"physics.segregation_params.omega0={OMEGA0}",
             "--set", "output.interval=1.0"], cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert abs(summary["fines_volume"]["relative_error"]) < 1e-10
    assert 0.0 <= summary["omega_granular"]["min"] and summary["omega_granular"]["max"] <= 1.0
    series = FieldSeries(out)
    m = radial_core(series.x, series.cells, series.at(len(series.times) - 1), series.times[-1], 0.3)
    print(m)
    assert m["core_cells"] >= 20 and m["surface_cells"] >= 20
    assert m["surface_omega"] < 0.95 * OMEGA0 and m["core_omega"] > 1.02 * OMEGA0
    assert m["bed_omega"] == pytest.approx(OMEGA0, rel=0.02)


def test_split_coupling_equals_monolithic_when_the_flow_ignores_the_fines(tmp_path):
    """solver.coupling = split solves the flow blocks, then the fines. Without material.mixture_diameter the
    flow does not depend on c, so the split answer is the monolithic one to solver tolerance; the fines
    volume is conserved either way."""
    from test_run_cli import COARSE_DRUM, last_fields, relative_difference

    fields = {}
    for coupling in ("monolithic", "split"):
        out = tmp_path / coupling
        run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", "time.end_time=0.3",
                 "--set", "physics.segregation=true", "--set", "material.fine_diameter=0.45e-3",
                 "--set", "material.coarse_diameter=0.9e-3", "--set", f"solver.coupling={coupling}"]
                + COARSE_DRUM, cwd=tmp_path)
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "completed" and summary["steps"] == 30
        assert abs(summary["fines_volume"]["relative_error"]) < 1e-10
        fields[coupling] = last_fields(out)
    for name in ("u", "phi", "fines"):
        difference = relative_difference(fields["monolithic"][name], fields["split"][name])
        print(name, difference)
        assert difference <= 1e-4, name     # Newton stops at atol 1e-6


@pytest.mark.mpi
def test_split_coupling_serial_and_two_ranks_agree(tmp_path):
    """The split coupling copies fields between the run's state and its two sub-models by their collapsed
    dof maps: under mpirun -n 2 the answer equals the serial one."""
    from test_run_cli import COARSE_DRUM, last_fields, relative_difference

    extra = ["--set", "physics.segregation=true", "--set", "material.fine_diameter=0.45e-3",
             "--set", "material.coarse_diameter=0.9e-3", "--set", "time.end_time=0.1",
             "--set", "solver.coupling=split"]
    fields = {}
    for ranks in (1, 2):
        out = tmp_path / f"ranks{ranks}"
        run_cli(["run", CASES / "drum.yaml", "--out", out] + extra + COARSE_DRUM, cwd=tmp_path, ranks=ranks)
        fields[ranks] = last_fields(out)
    for name in ("u", "p", "theta", "phi", "fines"):
        assert relative_difference(fields[1][name], fields[2][name]) <= 1e-8, name
