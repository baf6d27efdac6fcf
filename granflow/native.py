"""Functions of the native libraries this process has loaded (PETSc's, HDF5's) that their Python bindings
do not wrap, found by the library's name in /proc/self/maps: the very library the bindings use, whether
Debian's or one bundled inside a PyPI wheel."""
from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Iterable, List, Optional


def loaded_libraries(stem: str, symbol: str, exclude: str = "", also: Iterable[str] = ()) -> List[ctypes.CDLL]:
    """Every mapped library whose file name holds `stem` (and not `exclude`) and that has `symbol`, then those
    of the paths `also` (a process may hold two copies: h5py's wheel bundles its own HDF5 beside dolfinx's)."""
    paths = []
    try:
        with open("/proc/self/maps") as maps:
            paths = sorted({line.split()[-1] for line in maps if stem in line and ".so" in line})
    except OSError:
        pass
    found = []
    for path in [p for p in paths if not (exclude and exclude in Path(p).name)] + list(also):
        try:
            lib = ctypes.CDLL(path)
            getattr(lib, symbol)
            found.append(lib)
        except (OSError, AttributeError):
            continue
    return found


def loaded_library(stem: str, symbol: str, exclude: str = "", also: Iterable[str] = ()) -> Optional[ctypes.CDLL]:
    """The first of loaded_libraries, or None."""
    found = loaded_libraries(stem, symbol, exclude, also)
    return found[0] if found else None
