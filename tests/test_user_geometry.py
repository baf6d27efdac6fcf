"""User geometries (scene.family: gmsh): a .geo file's domain, its measures against exact values, the
errors a broken file gets before any meshing, and runs end to end (a hopper discharging, a tumbler
turning about a centre away from the file's origin)."""
import json
import math

import h5py
import pytest

from conftest import CASES, run_cli
from granflow.applicability import case_warnings, froude_number
from granflow.case import CaseError, load_case
from granflow.geometry import scene_outline

R = 0.04                         # the rounded corner of cases/geometries/eccentric_hopper.geo
POLYGON = [(0.0, 0.0), (0.015, 0.0), (0.08, 0.065), (0.08, 0.25), (-0.04, 0.25), (-0.04, 0.04)]


def shoelace(v):
    return 0.5 * sum(v[i][0] * v[(i + 1) % len(v)][1] - v[(i + 1) % len(v)][0] * v[i][1] for i in range(len(v)))


def segment_area(radius, angle):
    return 0.5 * radius * radius * (angle - math.sin(angle))


def test_hopper_outline_against_its_exact_measures():
    """The eccentric hopper: area = its polygon + the circular segment between the quarter arc and its chord;
    the sampled arc loses at most n segments of angle phi, n R^2/2 (phi - sin phi), phi its longest sample's
    angle; straight boundaries are exact; the outlet is the 15 mm slot centred at x = 7.5 mm."""
    case = load_case(CASES / "eccentric_hopper.yaml")
    shape = scene_outline(case)
    exact = shoelace(POLYGON) + segment_area(R, math.pi / 2)
    arc = [(a, b) for a, b in shape.edges() if a[0] < 0 and a[1] < 0.04 + 1e-12 and b[1] < 0.04 + 1e-12]
    phi = max(2 * math.asin(math.dist(a, b) / (2 * R)) for a, b in arc)
    bound = len(arc) * segment_area(R, phi)
    assert 0 <= exact - shape.area() <= bound * (1 + 1e-9)
    lengths = shape.boundary_lengths()
    assert lengths["outlet"] == pytest.approx(0.015, rel=1e-12)
    assert lengths["top"] == pytest.approx(0.12, rel=1e-12)
    assert lengths["wall"] == pytest.approx(0.065 * math.sqrt(2) + 0.185 + 0.21 + math.pi * R / 2, rel=1e-5)
    assert shape.outlet() == pytest.approx((0.0075, 0.015), rel=1e-12)
    assert shape.width_at(0.18) == pytest.approx(0.12, rel=1e-12)


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_mesh_command_on_the_hopper(tmp_path, ranks):
    """`granflow mesh` meshes the file (its arc, not the sampled polygon) with the case's sizes: tags wall,
    outlet and top; area within the P1 chords' loss of the exact one; well-shaped triangles; the same
    under mpirun -n 2."""
    out = tmp_path / "mesh"
    proc = run_cli(["mesh", CASES / "eccentric_hopper.yaml", "--out", out, "--set", "scene.mesh.size=0.008",
                    "--set", "scene.mesh.outlet_size=0.004"], cwd=tmp_path, ranks=ranks)
    report = json.loads(proc.stdout[proc.stdout.index("{"):])
    exact = shoelace(POLYGON) + segment_area(R, math.pi / 2)
    # the chords of the arc are at most ~1.5 bulk sizes long
    assert 0 <= exact - report["mesh"]["area"] <= (math.pi / 2) / (0.008 / R) * 2 * segment_area(R, 1.5 * 0.008 / R)
    assert set(report["mesh"]["boundary_lengths"]) == {"wall", "outlet", "top"}
    assert report["mesh"]["boundary_lengths"]["outlet"] == pytest.approx(0.015, rel=1e-9)
    assert report["mesh"]["min_angle_deg"] > 25.0
    assert report["ranks"] == ranks


GOOD = """Point(1) = {0, 0, 0}; Point(2) = {0.02, 0, 0}; Point(3) = {0.05, 0.05, 0}; Point(4) = {0.05, 0.15, 0};
Point(5) = {-0.05, 0.15, 0}; Point(6) = {-0.05, 0.05, 0};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 5}; Line(5) = {5, 6}; Line(6) = {6, 1};
Curve Loop(1) = {1, 2, 3, 4, 5, 6}; Plane Surface(1) = {1};
"""
GROUPS = """Physical Curve("outlet") = {1}; Physical Curve("wall") = {2, 3, 5, 6}; Physical Curve("top") = {4};
"""


def _case(tmp_path, geo, equipment="silo", extra=""):
    (tmp_path / "shape.geo").write_text(geo)
    fill = "fill_level: 0.1" if equipment == "silo" else "fill_fraction: 0.3"
    operation = "operation: {outlet_mode: free, planar_depth: 0.01}" if equipment == "silo" else ""
    (tmp_path / "case.yaml").write_text(f"scene:\n  family: gmsh\n  geometry: {{file: shape.geo, equipment: "
                                        f"{equipment}, {fill}{extra}}}\n  mesh: {{size: 0.01}}\n{operation}\n")
    return tmp_path / "case.yaml"


@pytest.mark.parametrize("geo,equipment,words", [
    (GOOD + GROUPS.replace('"wall"', '"Wall"'), "silo", ["'Wall'", "allowed: wall, outlet, top, axis"]),
    (GOOD + 'Physical Curve("outlet") = {1}; Physical Curve("wall") = {2, 3, 5}; Physical Curve("top") = {4};',
     "silo", ["curve 6", "from (-0.05, 0.05) to (0, 0)", "no physical"]),
    (GOOD + GROUPS.replace('"top"', '"inlet"'), "silo", ["'inlet'", "fill stage"]),
    (GOOD + GROUPS.replace('"top"', '"axis"'), "silo", ["'axis'", "axisymmetric"]),
    (GOOD + GROUPS.replace('("outlet") = {1}', '("outlet") = {2}').replace("{2, 3, 5, 6}", "{1, 3, 5, 6}"),
     "silo", ["outlet must be horizontal"]),
    (GOOD + 'Physical Curve("wall") = {1, 2, 3, 5, 6}; Physical Curve("top") = {4};', "silo",
     ["needs a physical curve 'outlet'"]),
    (GOOD + GROUPS, "tumbler", ["'outlet'", "tumbler", "allowed: wall"]),
    (GOOD + GROUPS + "Point(7) = {0, 0.3, 0}; Point(8) = {0.1, 0.3, 0}; Point(9) = {0, 0.4, 0};"
     "Line(7) = {7, 8}; Line(8) = {8, 9}; Line(9) = {9, 7}; Curve Loop(2) = {7, 8, 9}; Plane Surface(2) = {2};",
     "silo", ["2 surfaces", "exactly one"]),
    (GOOD + GROUPS + "Extrude {0, 0, 0.01} { Surface{1}; }", "silo", ["3D"]),
    (GOOD.replace("Line(6) = {6, 1};", "Line(6) = {6, 1};\nPoint(9) = {0.0, 0.1, 0}; Line(9) = {6, 9};")
     + GROUPS.replace("{2, 3, 5, 6}", "{2, 3, 5, 6, 9}"), "silo", ["curve 9", "not on the domain's boundary"]),
    (GOOD.replace("Line(6) = {6, 1};", "Point(7) = {0, 0.01, 0}; Line(6) = {6, 7};") + GROUPS, "silo",
     ["boundary is open at (0, 0.01)"]),
    (GOOD.replace("Plane Surface(1) = {1};", "Plane Surface(1) = {1, 2};") + GROUPS, "silo", ["gmsh cannot read it"]),
])
def test_broken_files_are_refused_with_the_reason(tmp_path, geo, equipment, words):
    """Each broken file is a CaseError on scene.geometry.file whose message names the group or curve and
    what is allowed; nothing is meshed."""
    with pytest.raises(CaseError) as err:
        load_case(_case(tmp_path, geo, equipment))
    message = str(err.value)
    assert "scene.geometry.file" in message and "shape.geo" in message
    for word in words:
        assert word in message
    assert not (tmp_path / "meshes").exists()


def test_missing_keys_and_files(tmp_path):
    """A gmsh case needs its file (not a folder), a bulk element size and the fill its equipment uses; a .msh is refused
    (it cannot take the case's sizes); the CLI exits 2 with the message."""
    path = _case(tmp_path, GOOD + GROUPS)
    text = path.read_text()
    for old, new, key in [("shape.geo", "nowhere.geo", "no such file"),
                          ("mesh: {size: 0.01}", "mesh: {}", "scene.mesh.size"),
                          ("fill_level: 0.1", "fill_level: 0.2", "below the top of the domain"),
                          ("fill_level: 0.1", "fill_fraction: 0.3", "applies to tumblers only"),
                          (", fill_level: 0.1", "", "scene.geometry.fill_level: required for a silo"),
                          ("outlet_mode: free, ", "", "operation.outlet_rate")]:
        path.write_text(text.replace(old, new))
        with pytest.raises(CaseError, match=key.replace(".", r"\.")):
            load_case(path)
    (tmp_path / "a_folder.geo").mkdir()
    path.write_text(text.replace("shape.geo", "a_folder.geo"))
    with pytest.raises(CaseError, match="'a_folder.geo' is a folder, not a file"):
        load_case(path)
    (tmp_path / "shape.msh").write_text("$MeshFormat\n")
    path.write_text(text.replace("shape.geo", "shape.msh"))
    with pytest.raises(CaseError, match=r"\.geo file is needed"):
        load_case(path)
    proc = run_cli(["mesh", path], cwd=tmp_path, check=False)
    assert proc.returncode == 2 and ".geo file is needed" in proc.stderr


def test_hopper_discharges_end_to_end(tmp_path):
    """The shipped example on a coarse mesh for 0.3 s: it runs, grains leave through the slot, and the granular
    and fines masses inside plus the outlet log are the initial ones (to the solver's tolerance)."""
    run = tmp_path / "run"
    run_cli(["run", CASES / "eccentric_hopper.yaml", "--out", run, "--set", "scene.mesh.size=0.008",
             "--set", "scene.mesh.outlet_size=0.003", "--set", "time.end_time=0.3", "--quiet"], cwd=tmp_path)
    s = json.loads((run / "summary.json").read_text())
    assert s["status"] == "completed"
    assert s["granular_balance"]["discharged_mass"] > 0
    assert abs(s["granular_balance"]["relative_error"]) < 1e-5
    assert abs(s["fines_balance"]["relative_error"]) < 1e-5


def test_user_tumbler_turns_about_its_centre(tmp_path):
    """A square tumbler drawn around (0.3, 0.2) in the file, rotation centre there: the mesh is centred on
    the origin (the rotating frame's axis), the case is a tumbler and a short run completes."""
    geo = ("Point(1) = {0.25, 0.15, 0}; Point(2) = {0.35, 0.15, 0}; Point(3) = {0.35, 0.25, 0};"
           "Point(4) = {0.25, 0.25, 0}; Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};"
           'Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1}; Physical Curve("wall") = {1, 2, 3, 4};')
    path = _case(tmp_path, geo, "tumbler", ", rotation_centre_x: 0.3, rotation_centre_y: 0.2")
    path.write_text(path.read_text() + "operation: {rotation_speed: 1.0}\ntime: {end_time: 0.05}\n"
                    "physics: {segregation: false}\n")
    case = load_case(path)
    assert case.is_tumbler
    shape = scene_outline(case)
    assert shape.bounds() == pytest.approx((-0.05, -0.05, 0.05, 0.05), abs=1e-12)
    assert shape.fill_area() == pytest.approx(0.3 * 0.01, rel=1e-9)
    # its Froude number about that centre: the corners, 0.05 sqrt(2) m off it, at 1 rad/s (rolling)
    assert froude_number(case) == pytest.approx(1.0 ** 2 * 0.05 * 2 ** 0.5 / 9.81, rel=1e-12)
    assert case_warnings(case) == []
    out = tmp_path / "mesh"
    proc = run_cli(["mesh", path, "--out", out], cwd=tmp_path)
    report = json.loads(proc.stdout[proc.stdout.index("{"):])
    assert report["mesh"]["area"] == pytest.approx(0.01, rel=1e-12)
    with h5py.File(out / "mesh.h5", "r") as h5:
        x = h5["Mesh/mesh/geometry"][:]
    assert (x[:, 0].min(), x[:, 1].min(), x[:, 0].max(), x[:, 1].max()) == pytest.approx((-0.05, -0.05, 0.05, 0.05),
                                                                                         abs=1e-12)
    run = tmp_path / "run"
    run_cli(["run", path, "--out", run, "--quiet"], cwd=tmp_path)
    s = json.loads((run / "summary.json").read_text())
    assert s["status"] == "completed"


def test_the_file_mesh_settings_give_way_to_the_case(tmp_path):
    """A file that asks for quadrangles (Recombine) and a transfinite curve still gets the case's triangles
    and sizes: the mesh loads (dolfinx takes one cell type), its area is the polygon's, and the case's
    size sets the cell count (about area / (sqrt(3)/4 h^2))."""
    geo = GOOD + "Recombine Surface{1};\nTransfinite Curve{4} = 40;\n" + GROUPS
    path = _case(tmp_path, geo)
    proc = run_cli(["mesh", path, "--out", tmp_path / "mesh", "--set", "scene.mesh.size=0.005"], cwd=tmp_path)
    report = json.loads(proc.stdout[proc.stdout.index("{"):])
    area = shoelace([(0, 0), (0.02, 0), (0.05, 0.05), (0.05, 0.15), (-0.05, 0.15), (-0.05, 0.05)])
    assert report["mesh"]["area"] == pytest.approx(area, rel=1e-12)
    assert 0.8 < report["mesh"]["cells"] / (area / (math.sqrt(3) / 4 * 0.005 ** 2)) < 1.25
