"""The README's trust and cost tables are the ones `benchmarks/claims.py` makes from the committed
results: no figure in them that no results file backs, and none that a re-run benchmark has changed."""
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def claims_module():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        spec = importlib.util.spec_from_file_location("claims", ROOT / "benchmarks" / "claims.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return module


def test_the_readme_tables_are_what_the_results_give():
    diff = claims_module().stale(ROOT / "README.md")
    assert not diff, "README.md is stale: run .venv/bin/python benchmarks/claims.py --readme README.md\n" + diff


def test_a_changed_result_is_caught(tmp_path, monkeypatch):
    """A README whose trust table says another number than the results fails the check."""
    claims = claims_module()
    text = (ROOT / "README.md").read_text()
    start = text.index(claims.TRUST_MARKERS[0])
    table = text[start:text.index(claims.TRUST_MARKERS[1])]
    number = next(w for w in table.split() if w.replace(".", "", 1).isdigit() and "." in w)
    changed = tmp_path / "README.md"
    changed.write_text(text[:start] + table.replace(number, f"{float(number) + 1:g}", 1)
                       + text[start + len(table):])
    assert claims.stale(changed)
