"""What a ParaView user sees, checked with ParaView itself (pvpython, installed by `scripts/install.sh
--paraview`; skipped where it is absent, as in CI): fields.xdmf and fields_lab.xdmf open in the default
reader (OpenDataFile picks ParaView 5.11's Xdmf3 reader) with every vertex and every field at the first
output time, t = 0, as at the last, over both parts of a resumed run; and benchmarks/paraview_picture.py
draws a tumbler and a silo with its default field."""
import json
import os
import shutil
import subprocess

import h5py
import pytest

from conftest import CASES, ROOT, run_cli
from test_run_cli import COARSE_DRUM

PVPYTHON = shutil.which("pvpython")
pytestmark = pytest.mark.skipif(PVPYTHON is None, reason="no pvpython (scripts/install.sh --paraview)")

READ = """
import json, sys
from paraview import simple as pv
out = {}
for path in sys.argv[1:]:
    reader = pv.OpenDataFile(path)
    reader.UpdatePipelineInformation()
    times = reader.TimestepValues
    times = list(times) if hasattr(times, "__len__") else [times]
    seen = []
    for t in (times[0], times[-1]):
        reader.UpdatePipeline(time=t)
        data = pv.servermanager.Fetch(reader)
        seen.append({"t": t, "points": data.GetNumberOfPoints(), "arrays": sorted(reader.PointData.keys())})
    out[path] = {"reader": reader.GetXMLName(), "times": len(times), "seen": seen}
print(json.dumps(out))
"""


def test_the_first_frame_loads_in_paraviews_default_reader(tmp_path):
    out = tmp_path / "drum"
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--set", "time.end_time=0.1"] + COARSE_DRUM, cwd=tmp_path)
    run_cli(["run", "--resume", out, "--set", "time.end_time=0.2", "--quiet"], cwd=tmp_path)
    script = tmp_path / "read.py"
    script.write_text(READ)
    files = [out / "fields.xdmf", out / "fields_lab.xdmf"]
    proc = subprocess.run([PVPYTHON, str(script)] + [str(f) for f in files], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout.strip().splitlines()[-1])
    with h5py.File(out / "fields.h5", "r") as h5:
        vertices = h5["Mesh/mesh/geometry"].shape[0]
    fields = {"u", "u_lab", "p", "theta", "phi", "eta", "shear_rate", "inertial_number"}
    for path in files:
        got = seen[str(path)]
        assert got["reader"].startswith("Xdmf3") and got["times"] == 5, got
        first, last = got["seen"]
        assert first["t"] == 0.0 and abs(last["t"] - 0.2) < 1e-9, got
        expected = sorted(fields - ({"u"} if path.name == "fields_lab.xdmf" else set()))
        for frame in (first, last):
            assert frame["points"] == vertices and frame["arrays"] == expected, (path.name, frame)


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="no xvfb-run (scripts/install.sh --paraview)")
def test_the_picture_script_draws_a_tumbler_and_a_silo_with_its_default_field(tmp_path):
    drum, silo = tmp_path / "drum", tmp_path / "silo"
    run_cli(["run", CASES / "drum.yaml", "--out", drum, "--set", "time.end_time=0.1"] + COARSE_DRUM, cwd=tmp_path)
    run_cli(["run", CASES / "silo_funnel.yaml", "--out", silo, "--set", "time.end_time=0.2", "--set",
             "scene.mesh.size=0.008", "--set", "scene.mesh.outlet_size=0.003", "--quiet"], cwd=tmp_path)
    for i, (run, field) in enumerate(((drum, "u_lab"), (silo, "u"))):
        png = tmp_path / f"{run.name}.png"
        # a display number of its own: xvfb-run -a took :99 again while the last one's server was ending
        server = str(200 + 10 * (os.getpid() % 50) + i)
        proc = subprocess.run(["xvfb-run", "-a", "-n", server, PVPYTHON, str(ROOT / "benchmarks" / "paraview_picture.py"),
                               str(run), str(png)], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert png.stat().st_size > 10000 and f"{field} on phi >= 1/2" in proc.stdout, proc.stdout
