"""The README's cost table is the one `benchmarks/speed.py --readme` makes from the committed results:
no figure in it that no results file backs."""
import importlib.util
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_readme_cost_table_is_regenerated(tmp_path):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        spec = importlib.util.spec_from_file_location("speed_benchmark", ROOT / "benchmarks" / "speed.py")
        speed = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(speed)
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    copy = tmp_path / "README.md"
    shutil.copy(ROOT / "README.md", copy)
    speed.readme_table(copy)
    assert copy.read_text() == (ROOT / "README.md").read_text(), \
        "README.md's cost table is stale: run .venv/bin/python benchmarks/speed.py --readme README.md"
