"""One case parameter: its kind, default, unit, description, source and allowed values (the case schema,
schema.py, is made of these; a registered law or mode owns the table of its own keys)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Tuple


@dataclass(frozen=True)
class Param:
    """One case parameter.

    kind: "float", "int", "bool", "str", "mapping" (free key/value pairs), "list" (of `choices`).
    gt/ge/lt/le bound numbers; choices bound strings and list items; optional allows null.
    """
    kind: str
    default: Any
    unit: str = "-"
    doc: str = ""
    source: str = ""
    gt: Optional[float] = None
    ge: Optional[float] = None
    lt: Optional[float] = None
    le: Optional[float] = None
    choices: Optional[Tuple[str, ...]] = None
    optional: bool = False
    required: bool = False

    def allowed(self) -> str:
        """Human-readable statement of the allowed values, used in error messages and docs."""
        if self.choices is not None:
            what = "one of " if self.kind != "list" else "a list of "
            return what + ", ".join(repr(c) for c in self.choices)
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        kind = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "a string",
                "mapping": "a mapping of key: value", "floats": "a list of numbers"}.get(self.kind, self.kind)
        text = kind + (" " + " and ".join(parts) if parts else "")
        if self.optional:
            text += " (or null)"
        return text


def F(default, unit="-", doc="", source="", **kw) -> Param:
    return Param("float", default, unit, doc, source, **kw)


def I(default, unit="-", doc="", source="", **kw) -> Param:  # noqa: E743 - short constructor name
    return Param("int", default, unit, doc, source, **kw)


def B(default, doc="", source="") -> Param:
    return Param("bool", default, "-", doc, source)


def S(default, doc="", choices=None, source="", **kw) -> Param:
    return Param("str", default, "-", doc, source, choices=choices, **kw)
