"""The gmsh library, kept from taking Ctrl-C away: gmsh's Python module sets SIGINT to the system default
(a silent kill, leaving a half-written mesh and a stale lock) when it is imported (gmsh 4.8) or
initialised (later releases, unless interruptible=False). Here granflow's own handler stays, so a Ctrl-C
while meshing ends the command with its one line (cli.main) once gmsh returns."""
from __future__ import annotations

import contextlib
import inspect
import signal
import sys


def _sigint():
    try:
        return signal.getsignal(signal.SIGINT)
    except ValueError:
        return None


def _restore(handler) -> None:
    if handler is None:
        return
    try:
        signal.signal(signal.SIGINT, handler)
    except ValueError:                  # not the main thread: nothing was changed there either
        pass


def module():
    """gmsh, imported without its module's `signal.signal(SIGINT, SIG_DFL)` taking effect: that request is
    answered with the handler in place and changes nothing (setting it and putting it back after the import
    would leave a moment in which a Ctrl-C delivered to any thread, an MPI or BLAS one too, kills at once)."""
    if "gmsh" in sys.modules:
        return sys.modules["gmsh"]
    real = signal.signal

    def keep_sigint(signum, handler):
        if signum == signal.SIGINT and handler == signal.SIG_DFL:
            return signal.getsignal(signum)
        return real(signum, handler)

    signal.signal = keep_sigint
    try:
        import gmsh
    finally:
        signal.signal = real
    return gmsh


@contextlib.contextmanager
def session(**options):
    """gmsh initialised (with `options`, quiet on the terminal) and finalised, SIGINT's handler as it was."""
    gmsh = module()
    handler = _sigint()
    if "interruptible" in inspect.signature(gmsh.initialize).parameters:
        options["interruptible"] = False
    gmsh.initialize(**options)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        yield gmsh
    finally:
        gmsh.finalize()
        _restore(handler)
