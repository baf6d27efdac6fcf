"""The run folder: which files are granflow's, whether a folder already holds a run, and the lock that
keeps two runs out of one folder.

`granflow run` refuses a folder that holds a run unless told to replace it (--overwrite) or continue it
(--resume); replacing removes only the files a run writes (RUN_OUTPUTS, RUN_PLOTS), never a user's own.
"""
from __future__ import annotations

import errno
import os
import shutil
import socket
from pathlib import Path

# What a run (and the reports after it) write into its folder.
RUN_OUTPUTS = ("summary.json", "steps.csv", "run.log", "fields.xdmf", "fields.h5", "outlet.csv", "samples.csv",
               "report.json", "tumbler.csv", "profiles.csv", "axis_profiles.csv", "fields_lab.xdmf",
               "fields_lab.h5", "fill.csv", "heap.json")
RUN_OUTPUT_PATTERNS = ("fields_from_*.xdmf", "fields_from_*.h5", "checkpoint")
RUN_PLOTS = ("outlet.png", "heap.png", "tumbler.png", "profile_data.png", "active_depth.png", "profiles_*.png", "velocity_*.png")
# A folder holds a run when one of these is there.
RUN_MARKERS = ("summary.json", "run.log", "steps.csv", "checkpoint")
LOCK_NAME = ".granflow.lock"


class RunFolderError(Exception):
    """A run folder that cannot be used; `code` is the exit status (2: the user's choice, 4: the system)."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code


def holds_a_run(folder: Path) -> bool:
    return any((Path(folder) / name).exists() for name in RUN_MARKERS)


def check(folder: Path, mode: str) -> None:
    """Before any meshing: can a run of this `mode` (new, overwrite, resume) use `folder`?"""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"{folder}: is a file, not a run folder")
    if mode == "resume":
        if not (folder / "checkpoint" / "state.json").is_file():
            raise RunFolderError(f"{folder}: no checkpoint to resume from (checkpoint/state.json); run without "
                                 "--resume to start a new run")
        return
    if mode == "new" and holds_a_run(folder):
        raise RunFolderError(f"{folder}: holds an earlier run; pass --overwrite to replace it (granflow removes "
                             "only the files it wrote) or --resume to continue it")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".granflow-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise RunFolderError(f"{folder}: cannot write there ({exc.strerror or exc})", code=4) from None


def clear_previous_outputs(folder: Path) -> None:
    """Remove an earlier run's outputs (only granflow's files), so a new run never sits beside an older
    run's report, logs or plots."""
    folder = Path(folder)
    paths = [folder / name for name in RUN_OUTPUTS]
    paths += [q for pattern in RUN_OUTPUT_PATTERNS for q in folder.glob(pattern)]
    paths += [q for pattern in RUN_PLOTS for q in (folder / "plots").glob(pattern)]
    for path in paths:
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    plots = folder / "plots"
    if plots.is_dir() and not any(plots.iterdir()):
        plots.rmdir()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Lock:
    """folder/.granflow.lock holding the pid and host of the run using the folder (rank 0 only). A lock
    whose process is gone (a killed run) is taken over."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / LOCK_NAME
        self.held = False

    def __enter__(self):
        me = f"{os.getpid()} {socket.gethostname()}\n"
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self.path.read_text().split() if self.path.is_file() else []
                pid = int(owner[0]) if owner and owner[0].isdigit() else None
                same_host = len(owner) < 2 or owner[1] == socket.gethostname()
                if pid is not None and (not same_host or _alive(pid)):
                    raise RunFolderError(f"{self.path.parent}: in use by granflow process {pid}"
                                         f"{'' if same_host else ' on ' + owner[1]} (lock {self.path}); wait for "
                                         "it to end or choose another --out") from None
                self.path.unlink(missing_ok=True)        # a stale lock: its run was killed
                continue
            except OSError as exc:
                if exc.errno in (errno.EROFS, errno.EACCES, errno.ENOSPC):
                    raise RunFolderError(f"{self.path.parent}: cannot write there ({exc.strerror})", code=4) from None
                raise
            with os.fdopen(fd, "w") as f:
                f.write(me)
            self.held = True
            return self
        raise RunFolderError(f"{self.path}: could not take the lock")

    def __exit__(self, *exc):
        if self.held:
            self.path.unlink(missing_ok=True)
            self.held = False
        return False
