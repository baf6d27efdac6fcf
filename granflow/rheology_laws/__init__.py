"""The rheology laws: the granular viscosity eta_g a case's physics.rheology.law names. One module of this
package per law, found and registered when the package is imported: a new law is one new module here (with
its section in docs/model.md and its test), nothing else.

A law's module registers one `RheologyLaw`, which owns everything about it: its name and description (the
schema's choices), its own keys of physics.rheology (`params`, merged into the schema's table), the
defaults it derives (the viscosity bounds; the interface band and the walls' Nitsche viscosity in silos),
the block whose field it needs (the granular temperature, the fluidity), its checks of a case, the UFL of
its viscosity (from the Mixture's state) and the friction that sets a heap's angle of repose.
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Callable, Dict, Optional

from ..param import Param
from ..registry import Registry


class RheologyLaw:
    name: str = ""
    description: str = ""              # one line for the schema's list of laws
    source: str = ""                   # where the law comes from
    block: Optional[str] = None        # the block (physics.<block>) whose field the viscosity is a function of
    needs_pressure: bool = True        # the viscosity needs the flow's pressure p+
    pressure_band: bool = True         # the interface band's pressure floor (physics.rheology.interface_pressure_band)
    params: Dict[str, Param] = {}      # the law's own keys of physics.rheology
    defaults: Dict[str, float] = {}    # physics.rheology keys whose null default is the law's (eta_min, eta_max)
    silo_interface_band: float = 0.0   # interface_pressure_band's default in silos (tumblers: 2)
    nitsche_viscosity: str = "granular"    # solver.nitsche_viscosity's default

    def check(self, case, fail: Callable[[str, str], None]) -> None:
        """Refuse a case the law cannot run (fail(key, message)); nothing by default."""

    def viscosity(self, mix):
        """eta_g (UFL) from the Mixture's state (physics/mixture.py), its bounds eta_min and eta_max included."""
        raise NotImplementedError

    def repose_friction(self, case) -> float:
        """The friction coefficient of the law's static material: a heap's angle of repose is its arctangent."""
        return case.physics.rheology.mu_s


LAWS: Registry[RheologyLaw] = Registry("rheology laws")
register = LAWS.register
law = LAWS.__getitem__


BLOCK_FIELDS = {"temperature": "granular temperature", "fluidity": "granular fluidity"}


def check_case(case, fail: Callable[[str, str], None]) -> None:
    """The law's blocks (physics.temperature, physics.fluidity: on for the law that needs it; the fluidity
    law has no state without its field, while artoni_theta without T1 runs at a constant theta_initial)
    and the law's own checks."""
    ph = case.physics
    chosen = law(ph.rheology.law)
    for block, what in BLOCK_FIELDS.items():
        needed = chosen.block == block
        if ph[block] and not needed:
            fail(f"physics.{block}", f"the rheology law {chosen.name!r} has no {what}: set it false or leave it out")
        elif block == "fluidity" and needed and ph.flow and not ph[block]:
            fail(f"physics.{block}", f"the rheology law {chosen.name!r} needs the {what}: set it true or leave it out")
    chosen.check(case, fail)


for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
