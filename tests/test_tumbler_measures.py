"""Tumbler measures on synthetic fields with a known answer: a bed below a plane surface tilted by beta,
with a surface-parallel velocity U (1 - s/h0) along the depth s: the chord angle is beta, the active depth
h0 at every chord point, the surface velocity U; the same numbers in a rotated (tumbler) frame."""
import math

import numpy as np
import pytest
from mpi4py import MPI

from granflow import fenicsx, frames
from granflow.case import load_case
from granflow.geometry import build_mesh
from granflow.postprocess.fields import rotation_matrix
from granflow.postprocess.tumbler import surface_measures

from conftest import CASES

BETA, H0, U, LEVEL = math.radians(30.0), 0.025, 0.12, -0.02


@pytest.fixture(scope="module")
def drum_mesh(tmp_path_factory):
    case = load_case(CASES / "drum.yaml", ["scene.mesh.size=0.003", "scene.mesh.surface_size=null"])
    scene = build_mesh(case, MPI.COMM_SELF, tmp_path_factory.mktemp("mesh"))
    x = scene.mesh.geometry.x[:, :2].copy()
    n = scene.mesh.topology.index_map(2).size_local
    cells = fenicsx.geometry_cells(scene.mesh)[:n]
    return x, cells


def synthetic_lab_fields(x):
    """Lab frame: surface through (0, LEVEL) descending to +x at angle BETA."""
    tangent = np.array([math.cos(BETA), -math.sin(BETA)])          # down-slope
    normal = np.array([-math.sin(BETA), -math.cos(BETA)])          # into the bed
    depth = (x - np.array([0.0, LEVEL])) @ normal                  # > 0 in the bed
    phi = 1 / (1 + np.exp(-depth / 0.002))
    speed = U * (1 - depth / H0)
    u = speed[:, None] * tangent[None, :]
    return {"phi": phi, "u_lab": u}


def check(measures):
    assert abs(measures["angle_deg"] - math.degrees(BETA)) < 0.5
    for prof in measures["profiles"]:
        assert prof["active_depth"] == pytest.approx(H0, rel=0.03), prof["fraction"]
        assert prof["surface_velocity"] == pytest.approx(U, rel=0.03)
        assert 0 < prof["active_depth"] < prof["bed_depth"]


def test_measures_in_the_lab_frame(drum_mesh):
    x, cells = drum_mesh
    check(surface_measures(x, cells, synthetic_lab_fields(x), t=0.0, omega=0.3))


def test_measures_from_a_rotated_tumbler_frame(drum_mesh):
    """The same lab picture seen from a tumbler turned by -omega t gives the same numbers."""
    x, cells = drum_mesh
    t, omega = 3.7, 0.3
    R = rotation_matrix(frames.lab_rotation_angle(t, omega))     # tumbler -> lab
    lab_x = x @ R.T                                               # where each tumbler node is in the lab
    lab = synthetic_lab_fields(lab_x)
    tumbler_fields = {"phi": lab["phi"], "u_lab": lab["u_lab"] @ R}   # vectors back in tumbler components
    check(surface_measures(x, cells, tumbler_fields, t=t, omega=omega))


def segment_area(c, r=0.1):
    """Area of the part of the circle of radius r beyond a line at signed distance c from its centre."""
    return r * r * math.acos(c / r) - c * math.sqrt(r * r - c * c)


def test_active_area_of_a_known_band(drum_mesh):
    """The active region is the band 0 < depth < H0 (down-slope velocity): its area is the difference of
    two circular segments; the granular area is the segment below the surface."""
    from granflow.postprocess.tumbler import active_layer, main_surface, mixing_potential

    x, cells = drum_mesh
    fields = synthetic_lab_fields(x)
    fields["theta"] = np.full(len(x), 1.5)
    surface = main_surface(x, cells, fields["phi"])
    layer = active_layer(x, cells, fields, surface)
    normal = np.array([-math.sin(BETA), -math.cos(BETA)])
    c0 = np.array([0.0, LEVEL]) @ normal
    assert layer["granular_area"] == pytest.approx(segment_area(c0), rel=0.02)
    assert layer["active_area"] == pytest.approx(segment_area(c0) - segment_area(c0 + H0), rel=0.03)
    assert layer["mean_theta"] == pytest.approx(1.5)
    assert 0 < layer["mean_speed"] < U
    fraction = layer["active_area"] / layer["granular_area"]
    assert mixing_potential(fraction, 1.5, layer["mean_speed"]) == pytest.approx(
        fraction * math.sqrt(1.5) / layer["mean_speed"])


def test_passive_departure_from_rigid_rotation(drum_mesh):
    """Below the active band the bed turns with the tumbler (departure 0) or stands still in the lab (1)."""
    from granflow.postprocess.tumbler import active_layer, main_surface

    x, cells = drum_mesh
    omega = 0.3
    fields = synthetic_lab_fields(x)
    normal = np.array([-math.sin(BETA), -math.cos(BETA)])
    deep = (x - np.array([0.0, LEVEL])) @ normal > H0
    w = frames.tumbler_rotation(omega)
    rigid = w * np.column_stack([-x[:, 1], x[:, 0]])
    surface = main_surface(x, cells, fields["phi"])
    departures = []
    for passive_velocity in (rigid, np.zeros_like(rigid)):
        fields["u_lab"][deep] = passive_velocity[deep]
        departures.append(active_layer(x, cells, fields, surface, omega)["passive_departure"])
    assert departures[0] == pytest.approx(0.0, abs=0.03)
    assert departures[1] == pytest.approx(1.0, abs=0.03)
    assert "passive_departure" not in active_layer(x, cells, fields, surface)


def test_interface_spread_of_a_sharp_and_of_a_broken_surface(drum_mesh):
    """A clean tanh surface (eps = 2 mm on a 3 mm mesh) spreads over about one band of 2 eps ln 9 along
    its chord; patches of phi = 1/2 scattered in the air raise the measure well above the warning level."""
    from granflow.postprocess.report import SPREAD_WARNING
    from granflow.postprocess.tumbler import interface_spread, main_surface

    x, cells = drum_mesh
    phi = synthetic_lab_fields(x)["phi"]
    surface = main_surface(x, cells, phi)
    clean = interface_spread(x, cells, phi, surface.length, 0.002)
    print("clean", clean)
    assert 0.8 < clean < 1.3
    broken = phi.copy()
    broken[(phi < 0.01) & (np.sin(200 * x[:, 0]) * np.sin(200 * x[:, 1]) > 0.3)] = 0.5
    assert interface_spread(x, cells, broken, surface.length, 0.002) > SPREAD_WARNING


def test_dem_measures_along_the_line_through_the_axis(drum_mesh):
    """The DEM's measures (dynamic angle from the bed's centroid, flowing-layer depth and surface speed on
    the line through the axis normal to the surface): a circular segment's centroid lies on that normal, so
    the angle is BETA, the surface |LEVEL| cos(BETA) from the axis, delta = H0 and the surface speed U."""
    from granflow.postprocess.tumbler import axis_line_measures

    x, cells = drum_mesh
    values = synthetic_lab_fields(x)
    m = axis_line_measures(x, cells, values["u_lab"], values["phi"])
    print({k: m[k] for k in ("dynamic_angle", "surface_distance", "flowing_layer_depth", "surface_speed")})
    assert m["dynamic_angle"] == pytest.approx(math.degrees(BETA), abs=0.5)   # phi's cell means at the wall
    assert m["surface_distance"] == pytest.approx(abs(LEVEL) * math.cos(BETA), rel=0.02)
    assert m["flowing_layer_depth"] == pytest.approx(H0, rel=0.03)
    assert m["surface_speed"] == pytest.approx(U, rel=0.03)


def test_results_json_has_no_bare_nan():
    """A measure that does not exist is null in the results files, not a bare NaN (not JSON)."""
    import json

    import numpy as np

    from granflow.output.json_text import dumps

    text = dumps({"h": float("nan"), "rows": [1.0, np.float64("inf"), {"x": np.float32(2.5)}], "s": "nan"})
    assert json.loads(text) == {"h": None, "rows": [1.0, None, {"x": 2.5}], "s": "nan"}
    assert "NaN" not in text and "Infinity" not in text


def test_interpolation_follows_the_mesh_it_is_given():
    """The interpolator reuses the last mesh's triangulation (a report interpolates several fields per frame);
    a linear field is interpolated exactly on each of two meshes in turn, so the reuse never serves the
    other mesh's triangles, nor one whose vertices moved (a rotated frame)."""
    from granflow.postprocess.fields import interpolator

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    cells = np.array([[0, 1, 2], [0, 2, 3]])
    rotated = square @ rotation_matrix(0.3).T
    shifted = square + np.array([2.0, 0.0])
    field = lambda x: 1.0 + 2.0 * x[:, 0] - 3.0 * x[:, 1]
    for x in (square, rotated, square, shifted, rotated):
        inside = x[cells].mean(axis=1)              # the cells' centroids, inside that mesh only
        values = interpolator(x, cells, field(x))(inside)
        assert np.allclose(values, field(inside), atol=1e-12)
    # the last mesh is the rotated one: the shifted square's centroids lie outside it
    assert np.all(np.isnan(interpolator(rotated, cells, field(rotated))(shifted[cells].mean(axis=1))))
