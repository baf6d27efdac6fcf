"""JSON as the standard has it: results hold NaN where a measure does not exist (no active depth, a run
that ended early), which json.dumps writes as a bare NaN that strict readers refuse; here it is null."""
from __future__ import annotations

import json
import math


def finite_or_null(value):
    """The structure with every non-finite float replaced by None (numpy scalars become floats)."""
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value, indent: int = 2) -> str:
    return json.dumps(finite_or_null(value), indent=indent, allow_nan=False)
