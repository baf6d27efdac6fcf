"""Generated sections of the project's documents: the text between a start and an end marker is rewritten
from the code or the results (the case reference from the schema, the README's cost table from the
benchmarks, docs/model.md's table of where each equation is implemented), so a document cannot drift from
what made it. `python -m granflow.output.generated` rewrites the model's table."""
from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Set, Tuple

from ..disk import replace_text


def replace_section(path, markers: Tuple[str, str], body: str) -> None:
    """Rewrite what lies between markers[0] and markers[1] in the file with body (ending in a newline)."""
    text = Path(path).read_text()
    start, end = text.index(markers[0]) + len(markers[0]), text.index(markers[1])
    replace_text(path, text[:start] + "\n" + body + text[end:])


MODEL_TAGS_MARKERS = ("<!-- model-tags:start -->", "<!-- model-tags:end -->")
_COMMENT_TAGS = re.compile(r"#[^\n]*?\(((?:[A-Z][0-9][a-z0-9]*)(?:,\s*[A-Z][0-9][a-z0-9]*)*)\)")


def _tag_key(tag: str):
    m = re.match(r"([A-Z])([0-9]+)(.*)", tag)
    return (m.group(1), int(m.group(2)), m.group(3))


def model_tags(package: Path) -> Dict[str, Set[str]]:
    """Each equation tag of docs/model.md that a comment in the package's code names (the tag, or tags
    separated by commas, in parentheses), mapped to the functions (module.function, the innermost
    definition) where the comment is."""
    package = Path(package)
    found: Dict[str, Set[str]] = defaultdict(set)
    for path in sorted(package.rglob("*.py")):
        source = path.read_text()
        definitions = [n for n in ast.walk(ast.parse(source)) if isinstance(n, (ast.FunctionDef, ast.ClassDef))]
        module = ".".join(path.relative_to(package.parent).with_suffix("").parts)
        for number, line in enumerate(source.split("\n"), 1):
            for match in _COMMENT_TAGS.finditer(line):
                inner = [d for d in definitions if d.lineno <= number <= d.end_lineno]
                where = min(inner, key=lambda d: d.end_lineno - d.lineno).name if inner else "(module)"
                for tag in re.split(r",\s*", match.group(1)):
                    found[tag].add(f"{module}.{where}")
    return found


def model_tags_table(package: Path) -> str:
    found = model_tags(package)
    rows: List[str] = ["| tag | implemented in |", "|---|---|"]
    for tag in sorted(found, key=_tag_key):
        rows.append(f"| {tag} | " + ", ".join(f"`{w}`" for w in sorted(found[tag])) + " |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    replace_section(root / "docs" / "model.md", MODEL_TAGS_MARKERS, model_tags_table(root / "granflow"))
