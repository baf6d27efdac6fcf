"""A silo run's stages (operation.stages): fill, rest, discharge, in this order.

- fill: the silo starts empty; grains are fed onto the heap under the feed point (physics/feed.py) at
  operation.fill_rate with the feed's fines fraction operation.fill_omega, the outlet closed, until the fed
  volume equals the bed below scene.geometry.fill_level (the bed a well-mixed start would have), so the fill
  lasts V_fill / fill_rate;
- rest: operation.rest_time with the outlet closed and no feed;
- discharge: the outlet opens (its ramp, operation.outlet_ramp, starts then) and runs to the end.

The schedule is a function of time alone, so a resumed run and the split solver's sub-models, which set
their own time, agree on it. A step never crosses a stage's end (the run steps onto it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List

BOUNDARY_TOLERANCE = 1e-9          # relative: a time within this of a stage's end belongs to that stage


@dataclass(frozen=True)
class Schedule:
    names: List[str]
    ends: List[float]                  # each stage's end time; the last is infinite

    def stage_at(self, t: float) -> str:
        """The stage the step that ends at t belongs to (a step ending on a stage's end is in it)."""
        for name, end in zip(self.names, self.ends):
            if t <= end * (1 + BOUNDARY_TOLERANCE):
                return name
        return self.names[-1]

    def next_end(self, t: float) -> float:
        """The first stage end after t (infinite in the last stage)."""
        return next((end for end in self.ends if end > t * (1 + BOUNDARY_TOLERANCE) + 1e-15), math.inf)

    def end(self, name: str) -> float:
        """When stage `name` ends (infinite for the last stage or one the run does not have)."""
        return self.ends[self.names.index(name)] if name in self.names else math.inf

    def start(self, name: str) -> float:
        """When stage `name` starts (0 for the first; infinite when the run has no such stage)."""
        if name not in self.names:
            return math.inf
        i = self.names.index(name)
        return 0.0 if i == 0 else self.ends[i - 1]

    @property
    def feeds(self) -> bool:
        return "fill" in self.names

    def feeding(self, t: float) -> bool:
        return self.stage_at(t) == "fill"

    def outlet_open(self, t: float) -> bool:
        return self.stage_at(t) == "discharge"

    def rows(self) -> List[dict]:
        """name, start, end of each stage (for summary.json; the last one's end is the run's)."""
        return [{"name": n, "start": self.start(n), "end": e if math.isfinite(e) else None}
                for n, e in zip(self.names, self.ends)]


def schedule(case, fill_volume: float) -> Schedule:
    """The case's stages; fill_volume: the real volume a fill stage feeds (physics.feed.fill_volume), which
    at operation.fill_rate sets its duration."""
    op = case.operation
    names = list(op.stages) if case.is_silo else ["rotation"]
    ends, t = [], 0.0
    for name in names[:-1]:
        t += fill_volume / op.fill_rate if name == "fill" else op.rest_time
        ends.append(t)
    return Schedule(names, ends + [math.inf])
