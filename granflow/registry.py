"""The registry of an extension axis (rheology laws, outlet modes, scene families): its objects by name, each
registered once by the module that defines it."""
from __future__ import annotations

from typing import Generic, TypeVar

T = TypeVar("T")


class Registry(dict, Generic[T]):
    def __init__(self, kind: str):
        super().__init__()
        self.kind = kind            # what the objects are, for the message of a name registered twice

    def register(self, item: T) -> T:
        """Add `item` under its name (a module's registration: `register(Law(...))`); returns it."""
        if item.name in self:
            raise ValueError(f"two {self.kind} named {item.name!r}")
        self[item.name] = item
        return item
