"""`granflow mesh` end to end, serial and under mpirun -n 2: XDMF with tags that h5py reads back."""
import json

import h5py
import numpy as np
import pytest

from conftest import CASES, run_cli

COARSE = {
    "drum": ["--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null"],
    "silo_funnel": ["--set", "scene.mesh.size=0.01", "--set", "scene.mesh.outlet_size=0.004"],
}


def _read_tags(h5file):
    with h5py.File(h5file, "r") as h5:
        groups = {}
        h5.visititems(lambda n, o: groups.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return groups


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
@pytest.mark.parametrize("name", ["drum", "silo_funnel"])
def test_mesh_command(tmp_path, name, ranks):
    out = tmp_path / "mesh"
    proc = run_cli(["mesh", CASES / f"{name}.yaml", "--out", out] + COARSE[name], cwd=tmp_path, ranks=ranks)
    report = json.loads(proc.stdout[proc.stdout.index("{"):])
    assert report["ranks"] == ranks
    assert (out / "mesh.xdmf").is_file() and report["msh"].endswith(".msh")
    data = _read_tags(out / "mesh.h5")
    facet_values = [v for k, v in data.items() if "boundaries" in k and k.endswith("Values")]
    cell_values = [v for k, v in data.items() if "domain" in k and k.endswith("Values")]
    assert facet_values and cell_values
    names = json.loads((out / "mesh.tags.json").read_text())["boundaries"]
    present = set(np.unique(np.concatenate(facet_values)).tolist())
    expected = {"drum": {"wall"}, "silo_funnel": {"wall", "outlet", "top", "axis"}}[name]
    assert present == {names[n] for n in expected}
    assert abs(report["mesh"]["area"] / report["exact"]["area"] - 1) < 5e-3
