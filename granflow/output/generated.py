"""Generated sections of the project's documents: the text between a start and an end marker is rewritten
from the code or the results (the case reference from the schema, the README's cost table from the
benchmarks), so a document cannot drift from what made it."""
from __future__ import annotations

from pathlib import Path
from typing import Tuple

from .disk import replace_text


def replace_section(path, markers: Tuple[str, str], body: str) -> None:
    """Rewrite what lies between markers[0] and markers[1] in the file with body (ending in a newline)."""
    text = Path(path).read_text()
    start, end = text.index(markers[0]) + len(markers[0]), text.index(markers[1])
    replace_text(path, text[:start] + "\n" + body + text[end:])
