"""The silo outlet's modes (operation.outlet_mode): one module of this package per mode, found and
registered when the package is imported; a new mode is one new module here (with its docs and its test).

A mode's module registers one `OutletMode`, which owns what the mode means: its description (the schema's
choices), the discharge rate Q it imposes or estimates (the scale of the stall and stagnation criteria),
whether the outlet velocity is imposed (a plug-flow profile scaled to Q and ramped from the opening,
physics/outlet.py) or the orifice is traction free (closed by a gate before the discharge stage; the air
it draws in carries no grains), the words a stalled discharge is reported in, and the checks of a case.
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Callable

from ..registry import Registry

OUTLET_KEYS = ("outlet_rate", "beverloo_C", "beverloo_k")


class OutletMode:
    name: str = ""
    description: str = ""
    imposed: bool = True               # u = the plug-flow profile of rate Q on the outlet (strong condition)
    rate_given: bool = False           # Q is the case's operation.outlet_rate (not a law's)
    # a stalled discharge's report: (what happened, what the outflow is compared with, why)
    stall_words = ("stalled", "discharge rate", "the outlet draws air")

    def rate(self, case, outline) -> float:
        """The volumetric discharge rate Q [m^3/s] (real volume: planar silos per operation.planar_depth)."""
        raise NotImplementedError

    def check(self, case, outline, fail: Callable[[str, str], None]) -> None:
        """Refuse a silo case the mode cannot run (fail(key, message)); nothing by default."""


MODES: Registry[OutletMode] = Registry("outlet modes")
register = MODES.register
mode = MODES.__getitem__


def of(case) -> OutletMode:
    """The case's outlet mode."""
    return MODES[case.operation.outlet_mode]


for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
