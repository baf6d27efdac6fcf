"""A full disk at any moment of a run (a real tmpfs of a chosen size, a real ENOSPC): one line naming the
file and the cause, exit 4, no HDF5 report or traceback, no temporary file left, a summary (where it fits)
saying the run failed, and a last good checkpoint that exists; given room, `--resume` from it ends with the
fields of an uninterrupted run. Needs root to mount the tmpfs (CI runs as root); skipped otherwise."""
import json
import math
import subprocess

import numpy as np
import pytest

from conftest import CASES, run_cli

from granflow.output import checkpoint
from granflow.postprocess.fields import FieldSeries
from test_run_cli import COARSE_DRUM

PAGE = 4096
RUN = ["run", CASES / "drum.yaml", "--set", "time.end_time=0.3", "--set", "output.checkpoint_steps=5"] + COARSE_DRUM


@pytest.fixture
def small_disk(tmp_path):
    """make(nbytes) -> a folder on its own tmpfs of that size; grow(folder) gives it room."""
    mounts = []

    def make(nbytes):
        folder = tmp_path / f"disk{len(mounts)}"
        folder.mkdir()
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={nbytes}", "tmpfs", str(folder)],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
        mounts.append(folder)
        return folder

    make.grow = lambda folder: subprocess.run(["mount", "-o", "remount,size=256m", str(folder)], check=True)
    yield make
    for folder in mounts:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def _pages(folder):
    """What the run folder takes on a tmpfs: its files, each rounded up to whole pages."""
    return sum(PAGE * math.ceil(p.stat().st_size / PAGE) for p in folder.rglob("*") if p.is_file())


def _fills_then_resumes(tmp_path, small_disk, fraction):
    straight = tmp_path / "straight"
    run_cli(RUN + ["--out", straight], cwd=tmp_path)
    disk = small_disk(PAGE * math.ceil(fraction * _pages(straight) / PAGE))
    out = disk / "run"
    proc = run_cli(RUN + ["--out", out], cwd=tmp_path, check=False)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 4, proc.stdout + proc.stderr
    assert len(lines) == 1 and lines[0].startswith(f"granflow: error: cannot write {out}/"), proc.stderr
    assert "No space left on device" in lines[0]
    assert not list(out.rglob("*.tmp*")), list(out.rglob("*.tmp*"))    # every temporary removed
    if (out / "summary.json").is_file():
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "failed" and summary["stop_reason"] == "write_error"
    last = checkpoint.describe(out)
    small_disk.grow(disk)
    if last is None:
        assert "no checkpoint had been written" in lines[0]
        run_cli(RUN + ["--out", out, "--overwrite"], cwd=tmp_path)
    else:
        assert f"the last good checkpoint is {last}" in lines[0] and f"granflow run --resume {out}" in lines[0]
        run_cli(["run", "--resume", out, "--quiet"], cwd=tmp_path)
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    series, whole = FieldSeries(out), FieldSeries(straight)
    assert not series.lost and np.allclose(series.times, whole.times, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(series.x, whole.x)
    a, b = series.at(-1), whole.at(-1)
    assert a.keys() == b.keys()
    for name in b:           # the same steps from the same state: the same numbers
        np.testing.assert_allclose(a[name], b[name], rtol=1e-10, atol=1e-14, err_msg=name)
    return lines[0], last


@pytest.mark.parametrize("fraction", [0.1, 0.6])
def test_a_disk_that_fills_is_one_line_and_the_run_resumes_to_the_uninterrupted_fields(tmp_path, small_disk, fraction):
    """At 10 % of the run's size the field file's HDF5 write fails before the first checkpoint; at 60 % a
    report's file after the last one (tests/test_full_disk.py's slow cases: 5 % to 95 %)."""
    line, last = _fills_then_resumes(tmp_path, small_disk, fraction)
    assert (last is None) == (fraction == 0.1), line
    assert ("fields.h5" in line) == (fraction == 0.1), line


@pytest.mark.slow
@pytest.mark.parametrize("fraction", [0.05, 0.2, 0.3, 0.4, 0.5, 0.8, 0.9, 0.95])
def test_a_disk_full_at_any_moment(tmp_path, small_disk, fraction):
    _fills_then_resumes(tmp_path, small_disk, fraction)
