"""The fields the physics blocks see, typed: each is solved for (a component of the mixed space, with its
test function) or imposed (a given UFL expression or Function, e.g. a verification's velocity), at the
new time level, at t_n and at t_{n-1}; a field the case does not have is None."""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Optional


@dataclass(frozen=True)
class Field:
    now: Any                 # at the new time level (the Newton iterate while solving)
    prev: Any                # at t_n
    older: Any               # at t_{n-1}
    test: Any = None         # the test function of a solved field; None for an imposed one

    @property
    def solved(self) -> bool:
        return self.test is not None


@dataclass
class Fields:
    u: Optional[Field] = None            # velocity (m/s), the flow block's
    p: Optional[Field] = None            # pressure above the air's hydrostatic pressure (Pa), the flow block's
    theta: Optional[Field] = None        # granular temperature (m^2/s^2), the temperature block's
    fluidity: Optional[Field] = None     # granular fluidity g (1/s), the fluidity block's
    phi: Optional[Field] = None          # phase indicator, the level set (-), the interface block's
    fines: Optional[Field] = None        # fines volume fraction c = phi omega (-), the segregation block's
    shear_rate: Optional[Field] = None   # imposed only: the uniform shear (1/s) of a verification column

    @classmethod
    def names(cls):
        return [f.name for f in fields(cls)]

    def set(self, name: str, field: Field) -> None:
        if name not in self.names():
            raise KeyError(f"no field {name!r}; fields are {', '.join(self.names())}")
        setattr(self, name, field)

    def get(self, name: str) -> Optional[Field]:
        return getattr(self, name)
