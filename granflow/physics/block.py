"""What every equation block is to the model: the fields it solves for (their elements, value scales and
initial values), its residual and its strong conditions. physics/model.py joins the active blocks."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, List, Tuple

from .. import fenicsx


@dataclass(frozen=True)
class FieldSpec:
    """A solved field: its name in physics.state.Fields and its Lagrange element."""
    name: str
    degree: int = 1
    vector: bool = False

    def element(self, mesh):
        return fenicsx.lagrange(mesh, self.degree, self.vector)


class Block:
    """One equation block, switched on by physics.<name> in the case."""

    name: str = ""
    fields: Tuple[FieldSpec, ...] = ()

    def field_specs(self, case) -> Tuple[FieldSpec, ...]:
        """The fields' elements for this case (their names are always `fields`')."""
        return self.fields

    def residual(self, ctx, mix):
        """The block's residual form, made dimensionless by its scale."""
        raise NotImplementedError

    def dirichlet_conditions(self, ctx, W, index: Dict[str, int]) -> List:
        """Strong conditions on the mixed space W (index: field name -> its subspace)."""
        return []

    def value_scales(self, ctx) -> Dict[str, float]:
        """The scale of each of its fields' values (Newton's update test, the step's error estimate)."""
        raise NotImplementedError

    def initial_values(self, case, level: float, solved) -> Dict[str, Callable]:
        """Each field's initial value as a callable of the coordinates x (shape (2, n)); level is the
        initial free surface's height, solved the names of the model's solved fields."""
        raise NotImplementedError
