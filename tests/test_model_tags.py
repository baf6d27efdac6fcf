"""docs/model.md's table of where each equation is implemented is what the code's comments say, and the
document and the code name the same tags: an equation documented but implemented nowhere, or a tag in the
code that the document does not define, fails."""
import re
from pathlib import Path

from granflow.output.generated import MODEL_TAGS_MARKERS, model_tags, model_tags_table

ROOT = Path(__file__).resolve().parents[1]


def test_the_tag_table_is_current_and_complete():
    text = (ROOT / "docs" / "model.md").read_text()
    start, end = (text.index(m) for m in MODEL_TAGS_MARKERS)
    table, prose = text[start + len(MODEL_TAGS_MARKERS[0]):end], text[:start] + text[end:]
    assert table.strip() == model_tags_table(ROOT / "granflow").strip(), "run: python -m granflow.output.generated"
    documented = set(re.findall(r"\(([A-Z][0-9][a-z0-9]*)\)", prose))
    implemented = set(model_tags(ROOT / "granflow"))
    assert documented - implemented == set(), "documented but implemented nowhere"
    assert implemented - documented == set(), "named in the code, not defined in docs/model.md"
