"""Every file a run writes goes through here, so that a failure of the system (a full disk, a device
error, a permission) is one WriteError naming the file, whoever wrote it: Python, matplotlib, or HDF5
inside dolfinx. Whole files are written to a temporary name beside the old one and then renamed over it,
so a failed write keeps the last complete version.

HDF5 prints its error stack to the terminal by itself (~40 lines for one full disk); `quiet_hdf5` replaces
that printing by a record of the stack, from which a failed field write learns its cause (the errno of
the system call that failed) instead of dolfinx's "Failed to close HDF5 dataset".
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
from pathlib import Path
from typing import List, Optional, Union

from .native import loaded_libraries


class WriteError(OSError):
    """A file that could not be written: errno, strerror and filename as an OSError's."""


def _raise(path: Path, exc: OSError):
    code = exc.errno if exc.errno is not None else errno.EIO
    raise WriteError(code, exc.strerror or os.strerror(code), str(path)) from None


@contextlib.contextmanager
def writing(path: Union[str, Path], hdf5: bool = False):
    """Whatever the block writes to `path`: an OSError becomes a WriteError naming it; with `hdf5`, so does
    HDF5's RuntimeError (dolfinx's XDMF), with the cause HDF5 recorded (hdf5_cause)."""
    _HDF5.errors.clear()
    try:
        yield
    except WriteError:
        raise
    except OSError as exc:
        _raise(Path(path), exc)
    except RuntimeError as exc:
        if not hdf5:
            raise
        code = hdf5_cause(Path(path))
        raise WriteError(code, f"{os.strerror(code)} (HDF5: {exc})", str(path)) from None


def replace_bytes(path: Union[str, Path], data: bytes) -> None:
    """path <- data, atomically (a temporary file, then a rename; the temporary is removed if it fails)."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")     # this process's own (sweep members share caches)
    with writing(path):
        try:
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
        except OSError:
            tmp.unlink(missing_ok=True)
            raise
        os.replace(tmp, path)


def replace_text(path: Union[str, Path], text: str) -> None:
    replace_bytes(path, text.encode())


def append_text(path: Union[str, Path], text: str) -> None:
    with writing(path), open(path, "a") as f:
        f.write(text)


def free_bytes(path: Path) -> Optional[int]:
    """Bytes free for this user on the file system holding path (its nearest existing folder)."""
    folder = Path(path)
    while not folder.is_dir() and folder != folder.parent:
        folder = folder.parent
    try:
        st = os.statvfs(folder)
    except OSError:
        return None
    return st.f_bavail * st.f_frsize


FULL_BYTES = 1 << 20        # a disk with less than this free is taken as full when HDF5 does not say why


def hdf5_cause(path: Path) -> int:
    """The errno of HDF5's failed write: the one its recorded stack names (the system call's), else ENOSPC
    on a disk with less than FULL_BYTES free, EACCES in a folder this process cannot write, EIO otherwise."""
    for line in reversed(_HDF5.errors):
        found = re.search(r"errno = (\d+)", line)
        if found and int(found.group(1)) != 0:
            return int(found.group(1))
    free = free_bytes(path)
    if free is not None and free < FULL_BYTES:
        return errno.ENOSPC
    if not os.access(Path(path).parent, os.W_OK):
        return errno.EACCES
    return errno.EIO


class _Hdf5Errors:
    """HDF5's automatic error printing, replaced (H5Eset_auto2) by a walk of its stack into `errors`, in the
    HDF5 library this process loaded (native.loaded_library)."""

    KEEP = 64

    def __init__(self):
        self.errors: List[str] = []
        self.installed = False
        self._callbacks = None

    def install(self) -> bool:
        if self.installed:
            return True
        libraries = loaded_libraries("libhdf5", "H5Eset_auto2", exclude="_hl")
        if not libraries:
            return False
        hid_t = ctypes.c_int64

        class Error(ctypes.Structure):          # H5E_error2_t
            _fields_ = [("cls_id", hid_t), ("maj_num", hid_t), ("min_num", hid_t), ("line", ctypes.c_uint),
                        ("func_name", ctypes.c_char_p), ("file_name", ctypes.c_char_p), ("desc", ctypes.c_char_p)]

        walk_t = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_uint, ctypes.POINTER(Error), ctypes.c_void_p)
        auto_t = ctypes.CFUNCTYPE(ctypes.c_int, hid_t, ctypes.c_void_p)

        def walk(_n, error, _data):
            e = error.contents
            self.errors.append(f"{(e.func_name or b'').decode(errors='replace')}: "
                               f"{(e.desc or b'').decode(errors='replace')}")
            del self.errors[:-self.KEEP]
            return 0

        walker = walk_t(walk)
        callbacks = [walker]
        for lib in libraries:                 # each copy of HDF5 (dolfinx's, h5py's) has its own error stack
            lib.H5Eset_auto2.argtypes = [hid_t, auto_t, ctypes.c_void_p]
            lib.H5Ewalk2.argtypes = [hid_t, ctypes.c_int, walk_t, ctypes.c_void_p]

            def record(stack, _data, lib=lib):
                lib.H5Ewalk2(hid_t(stack), 0, walker, None)   # H5E_WALK_UPWARD: the failed system call first
                return 0

            callbacks.append(auto_t(record))
            self.installed = lib.H5Eset_auto2(0, callbacks[-1], None) >= 0 or self.installed   # 0: H5E_DEFAULT
        self._callbacks = callbacks           # kept alive as long as HDF5 may call them
        return self.installed


_HDF5 = _Hdf5Errors()


def quiet_hdf5() -> bool:
    """HDF5's errors recorded instead of printed (once dolfinx has loaded HDF5); False where its library
    was not found (its errors are then printed as before)."""
    return _HDF5.install()
