"""Functions of the native libraries this process has loaded (PETSc's, HDF5's) that their Python bindings
do not wrap, found by the library's name in /proc/self/maps: the very library the bindings use, whether
Debian's or one bundled inside a PyPI wheel."""
from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Iterable, Optional


def loaded_library(stem: str, symbol: str, exclude: str = "", also: Iterable[str] = ()) -> Optional[ctypes.CDLL]:
    """The first mapped library whose file name holds `stem` (and not `exclude`) and that has `symbol`, then
    the paths `also`; None where none has it."""
    paths = []
    try:
        with open("/proc/self/maps") as maps:
            paths = sorted({line.split()[-1] for line in maps if stem in line and ".so" in line})
    except OSError:
        pass
    for path in [p for p in paths if not (exclude and exclude in Path(p).name)] + list(also):
        try:
            lib = ctypes.CDLL(path)
            getattr(lib, symbol)
            return lib
        except (OSError, AttributeError):
            continue
    return None
