"""The `granflow` command: parses arguments and hands a validated Case to the right module."""
from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from pathlib import Path
from typing import List, Optional

# Before numpy or PETSc loads OpenBLAS: its threads spin on MUMPS's small fronts (the speed benchmark's
# "OpenBLAS 2 threads" rows: 2.7x the wall time of one thread), and under mpirun they oversubscribe the
# cores. The user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .case import CaseError, check_mesh_size, load_case  # noqa: E402
from .output import json_text  # noqa: E402
from .disk import WriteError  # noqa: E402


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = argparse.ArgumentParser(prog="granflow", description=__doc__)
    p.add_argument("--version", action="version", version=f"granflow {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def with_case(name: str, help_: str, optional: bool = False) -> argparse.ArgumentParser:
        sp = sub.add_parser(name, help=help_, description=help_)
        if optional:
            sp.add_argument("case", nargs="?", default=None,
                            help="case YAML file (with --resume: the run folder's case.yaml unless given)")
        else:
            sp.add_argument("case", help="case YAML file")
        sp.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                        help="override a case value (repeatable), e.g. --set scene.mesh.size=0.01")
        return sp

    with_case("check", "validate a case and print it resolved, defaults filled in")
    sp = with_case("mesh", "build the scene mesh, write .msh and XDMF (with tags), report its measures")
    sp.add_argument("--out", default=None, help="output folder (default meshes/<case name>/)")
    sp = with_case("run", "run the case: fields.xdmf, summary.json, steps.csv, checkpoints in the run folder",
                   optional=True)
    sp.add_argument("--out", default=None, help="run folder (default runs/<case name>/)")
    sp.add_argument("--resume", default=None, metavar="RUN_DIR", help="continue from RUN_DIR's checkpoint, with "
                    "the case it was run with (a case file or --set may change only the end time, the outputs and "
                    "the stop settings)")
    sp.add_argument("--overwrite", action="store_true", help="replace the run in the folder (only the files "
                    "granflow wrote are removed); without it a folder that holds a run is refused")
    sp.add_argument("--quiet", action="store_true", help="no progress line")
    sp = sub.add_parser("sweep", help="run cases over the product of --vary values; sweep.csv, sweep.json, plots/")
    sp.add_argument("cases", nargs="+", help="case YAML files (each is swept)")
    sp.add_argument("--vary", action="append", default=[], metavar="KEY.PATH=V1,V2,...",
                    help="values of one case key (repeatable: the sweep is the product)")
    sp.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                    help="override a case value in every run (repeatable)")
    sp.add_argument("--out", default="runs/sweep", help="sweep folder (default runs/sweep)")
    sp.add_argument("--jobs", type=int, default=1, help="runs at a time (each is one serial process)")
    sp = sub.add_parser("report", help="tumbler measures of a finished run (tumbler.csv, profiles.csv, plots/)")
    sp.add_argument("run_dir", help="run folder (with case.yaml and fields.h5)")
    sp = sub.add_parser("compare", help="NRMSE of a silo run's normalized fines fraction against measured points")
    sp.add_argument("run_dir")
    sp.add_argument("data", help="CSV: '#' header naming the source; columns fraction_discharged, "
                                 "normalized_fines_fraction")
    sp = with_case("fit", "calibrate one case constant against a measured silo outlet curve (NRMSE, bounded "
                          "scalar search): fit.json, plots/fit.png, one run folder per trial")
    sp.add_argument("data", help="CSV as for compare: '#' header naming the source; columns fraction_discharged, "
                                 "normalized_fines_fraction")
    sp.add_argument("--param", required=True, metavar="KEY.PATH", help="the constant to calibrate, e.g. "
                    "physics.segregation_params.percolation.K")
    sp.add_argument("--bounds", default=None, metavar="LO,HI", help="search interval (default: half and twice "
                    "the case's value)")
    sp.add_argument("--out", default=None, help="fit folder (default runs/<case name>_fit/)")
    sp.add_argument("--max-trials", type=int, default=20, help="at most this many runs (default 20)")
    sp.add_argument("--xtol", type=float, default=0.005, help="stop when the value is known to this fraction "
                    "of the interval (default 0.005)")
    sp = sub.add_parser("schema", help="print the case reference (Markdown) generated from the schema")
    sp.add_argument("--readme", default=None, metavar="FILE.md",
                    help="rewrite the case reference between the markers of this file instead "
                         "(docs/case-reference.md)")
    return p


def quiet_compilers() -> None:
    """The form compiler's C builds log every compiler command at INFO through the root logger (setuptools'
    distutils log, which resets the root's level on every build): a filter on the root logger keeps only its
    warnings and errors. Named loggers (ffcx, dolfinx) are untouched."""
    root = logging.getLogger()
    if _warnings_only not in root.filters:
        root.addFilter(_warnings_only)


def _warnings_only(record) -> bool:
    return record.levelno >= logging.WARNING


class Terminated(BaseException):
    """SIGTERM outside a run's time loop (meshing, compiling, the reports): ends the command as Ctrl-C does."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _terminate(signum, frame):
    raise Terminated(signum)


# What the command is doing, for the line an interrupt prints: (the doing, a run folder whose checkpoint
# the line names, or None)
_DOING = {"text": "", "run_dir": None}


def _doing(text: str, run_dir: Optional[Path] = None) -> None:
    _DOING.update(text=text, run_dir=run_dir)


def main(argv: Optional[List[str]] = None) -> int:
    """The command; Ctrl-C or SIGTERM outside a run's time loop (whose own handler ends the step first) is one
    line saying what was interrupted, exit 130 / 143, never a traceback."""
    import signal

    _doing("")
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:                      # not the main thread: Python's handling
        previous = None
    try:
        return _main(argv)
    except (KeyboardInterrupt, Terminated) as exc:
        signal.signal(signal.SIGINT, signal.SIG_IGN)         # a further Ctrl-C cannot break the line below
        signum = exc.signum if isinstance(exc, Terminated) else signal.SIGINT
        run_dir = _DOING["run_dir"]
        text = f"granflow: interrupted by {signal.Signals(signum).name}{_DOING['text']}"
        if run_dir is not None and (Path(run_dir) / "checkpoint" / "state.json").is_file():
            text += f"; its last checkpoint is in {Path(run_dir) / 'checkpoint'}: granflow run --resume {run_dir}"
        print(text, file=sys.stderr, flush=True)
        return 128 + signum
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
            signal.signal(signal.SIGINT, signal.default_int_handler)


def _main(argv: Optional[List[str]] = None) -> int:
    quiet_compilers()
    args = _parser().parse_args(argv)
    try:
        if args.command == "schema":
            return _schema(args.readme)
        if args.command == "report":
            return _report(Path(args.run_dir))
        if args.command == "compare":
            return _compare(Path(args.run_dir), Path(args.data))
        if args.command == "sweep":
            from .sweep import sweep
            return sweep(args.cases, args.vary, args.overrides, Path(args.out), args.jobs)
        if args.command == "fit":
            from .fit import Fit
            fit = Fit(args.case, Path(args.data), args.param, args.bounds, args.overrides,
                      Path(args.out) if args.out else None, args.max_trials, args.xtol)
        elif args.command == "run" and args.resume:
            from .case import resume_case
            case = resume_case(args.resume, args.case, args.overrides)
        elif args.case is None:
            raise CaseError("granflow run", "CASE", "a case file is needed, or --resume RUN_DIR to continue a run")
        else:
            case = load_case(args.case, args.overrides)
            if args.command in ("check", "mesh", "run"):          # check makes every check run makes
                check_mesh_size(case)
    except CaseError as exc:
        print(f"granflow: error: {exc}", file=sys.stderr)
        return 2
    if args.command == "fit":
        return fit.run()
    if args.command == "check":
        sys.stdout.write(case.to_yaml())
        from .applicability import case_warnings
        for text in case_warnings(case):
            print(f"granflow: warning: {case.source}: {text}", file=sys.stderr)
        return 0
    if args.command == "mesh":
        return _mesh(case, args.out)
    if args.command == "run":
        return _run(case, args)
    return 1


MARKERS = ("<!-- case-reference:start (generated by `granflow schema --readme docs/case-reference.md`) -->",
           "<!-- case-reference:end -->")


def _schema(readme: Optional[str]) -> int:
    from .schema import markdown_reference

    table = markdown_reference()
    if readme is None:
        sys.stdout.write(table)
        return 0
    from .output.generated import replace_section
    try:
        replace_section(readme, MARKERS, table)
    except OSError as exc:
        print(f"granflow: error: {readme}: {exc.strerror} (schema --readme rewrites the case reference in an "
              "existing file)", file=sys.stderr)
        return 2
    except ValueError:
        print(f"granflow: error: {readme}: its case-reference markers are missing: {MARKERS[0]} ... {MARKERS[1]}",
              file=sys.stderr)
        return 2
    return 0


def _run(case, args) -> int:
    from mpi4py import MPI

    from .output.run_folder import Lock, RunFolderError, check
    from .simulation import Run

    comm = MPI.COMM_WORLD
    if args.resume and (args.out or args.overwrite):
        print("granflow: error: --resume continues the run in its own folder: no --out or --overwrite with it",
              file=sys.stderr)
        return 2
    run_dir = Path(args.resume or args.out or case.run_dir)
    mode = "resume" if args.resume else "overwrite" if args.overwrite else "new"
    lock = Lock(run_dir)
    problem = None
    if comm.rank == 0:                       # before any meshing: the folder, then the lock
        try:
            check(run_dir, mode)
            lock.__enter__()
        except RunFolderError as exc:
            problem = (str(exc), exc.code)
    problem = comm.bcast(problem, root=0)
    if problem is not None:
        print(f"granflow: error: {problem[0]}", file=sys.stderr)
        return problem[1]
    from .output.checkpoint import CheckpointError

    try:
        _doing(" while meshing and compiling the forms")
        run = Run(case, run_dir, quiet=args.quiet)
        _doing(" during the run, before its time loop or a second time in it (the step it was in is lost)",
               run_dir)
        status = run.execute(resume=args.resume is not None)
        # the views and reports take seconds: a signal then waits for them (a Ctrl-C inside an extension
        # module's import or an HDF5 read is printed as "Exception ignored", not raised)
        with _held_signals() as held:
            if comm.rank == 0 and (run_dir / "summary.json").is_file():
                _post_process(case, run_dir, args.quiet)
        if held:        # the run's status stands: what it computed and reported is complete
            print(f"granflow: interrupted by {held[0].name} while writing the views and reports: they were "
                  "finished first", file=sys.stderr, flush=True)
    except CheckpointError as exc:
        print(f"granflow: error: cannot resume: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:           # the environment: a full disk, a folder that vanished, permissions
        return _environment_failed(exc, run_dir, comm)
    finally:
        lock.__exit__(None, None, None)
    return status


def _post_process(case, run_dir: Path, quiet: bool) -> None:
    """After the run (rank 0): the ParaView views, a tumbler's report, a silo's outlet plot and heap report."""
    if (run_dir / "fields.h5").is_file():
        from . import frames
        from .postprocess.fields import FieldSeries
        from .postprocess.paraview import write_views
        series = FieldSeries(run_dir)
        write_views(run_dir, frames.solved_rotation_speed(case) if case.is_tumbler else None, series)
        if series.lost:
            print(f"granflow: warning: {', '.join(p.name for p in series.lost)} cannot be read (a run killed while "
                  "writing it): its outputs are lost; fields.xdmf holds every other output", file=sys.stderr)
        if case.is_tumbler:
            _report(run_dir, quiet)   # a failed run's report covers the times it reached, and says so
    if case.is_silo and (run_dir / "outlet.csv").is_file():
        from .postprocess.silo import outlet_plot
        outlet_plot(run_dir, case.output.data)
    if case.is_silo and "fill" in case.operation.stages and (run_dir / "fields.h5").is_file():
        from .postprocess.heap import heap_report
        heap_report(run_dir, case)


@contextlib.contextmanager
def _held_signals():
    """SIGINT and SIGTERM held while the block runs: the list yielded collects those that came (as
    signal.Signals), for the caller to act on after it."""
    import signal

    held: List[signal.Signals] = []
    previous = {}
    try:
        for s in (signal.SIGINT, signal.SIGTERM):
            previous[s] = signal.signal(s, lambda signum, frame: held.append(signal.Signals(signum)))
    except ValueError:                      # not the main thread: nothing to hold
        pass
    try:
        yield held
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _environment_failed(exc: OSError, run_dir: Path, comm) -> int:
    """A write (or a read) the system refused: one line naming the file, the cause and the last good
    checkpoint, exit 4. Under mpirun a write of rank 0 alone leaves the other ranks in a collective
    operation, so the job is aborted (after the line)."""
    from .output.checkpoint import describe
    from .output.summary import mark_failed

    if comm.rank == 0:
        doing = "cannot write" if isinstance(exc, WriteError) else "system error on"
        where = f"{doing} {exc.filename}: " if exc.filename else ""
        last = describe(run_dir)
        then = (f"the last good checkpoint is {last}: once the cause is mended, continue with "
                f"granflow run --resume {run_dir}" if last else "no checkpoint had been written: run it again "
                "once the cause is mended")
        print(f"granflow: error: {where}{exc.strerror or exc}; {then}", file=sys.stderr)
        sys.stderr.flush()
    if isinstance(exc, WriteError):
        if comm.rank == 0:
            mark_failed(run_dir / "summary.json", f"cannot write {exc.filename}: {exc.strerror}")
        # the line above is the whole story: HDF5 reports, as the process exits, the file it could not
        # close on the full disk ("infinite loop closing library"); that report is not the user's. Python's
        # exit handlers run before the C library's, so stderr is closed to it then (not before: a caller of
        # main() in this process keeps its stderr)
        import atexit
        atexit.register(lambda: os.dup2(os.open(os.devnull, os.O_WRONLY), 2))
    if comm.size > 1:
        comm.Abort(4)
    return 4


def _compare(run_dir: Path, data: Path) -> int:
    from .postprocess.silo import read_measured, samples_of, score

    samples = samples_of(run_dir)
    if not samples:
        print(f"granflow: error: {run_dir}: no samples.csv (a silo run with segregation writes it)", file=sys.stderr)
        return 2
    try:
        dx, dy, source = read_measured(data)
    except (OSError, KeyError, ValueError) as exc:
        print(f"granflow: error: {data}: {exc}", file=sys.stderr)
        return 2
    mx, _, used, value = score(samples, dx, dy)
    if used == 0:
        print(f"granflow: error: {run_dir}'s samples (x = {min(mx):.3g} to {max(mx):.3g}) and {data}'s points "
              f"(x = {min(dx):.3g} to {max(dx):.3g}) do not overlap: nothing to compare", file=sys.stderr)
        return 2
    print(json_text.dumps({"run": str(run_dir), "data": str(data), "source": source,
                      "samples_mode": samples[0].get("samples_mode", "fixed_volume"), "points": len(dx),
                      "points_used": used, "points_outside_model": len(dx) - used,
                      "nrmse": value}))
    return 0


def _report(run_dir: Path, quiet: bool = False) -> int:
    """`granflow report` (and a tumbler run's end): the report's files, and its JSON on stdout (strict JSON:
    a measure that does not exist is null) unless quiet."""
    from .postprocess.report import tumbler_report

    if not (run_dir / "case.yaml").is_file() or not (run_dir / "fields.h5").is_file():
        print(f"granflow: error: {run_dir}: not a run folder (needs case.yaml and fields.h5)", file=sys.stderr)
        return 2
    try:
        summary = tumbler_report(run_dir)
    except (ValueError, KeyError) as exc:
        print(f"granflow: report: {exc}", file=sys.stderr)
        return 2
    if not quiet:
        print(json_text.dumps(summary))
    return 0


def _mesh(case, out: Optional[str]) -> int:
    from mpi4py import MPI

    from .geometry import build_mesh, mesh_measures, write_xdmf

    folder = Path(out) if out else Path("meshes") / case.name
    scene = build_mesh(case, MPI.COMM_WORLD, folder)
    xdmf = folder / "mesh.xdmf"
    write_xdmf(scene, xdmf)
    measured = mesh_measures(scene)
    if MPI.COMM_WORLD.rank == 0:
        exact = scene.outline.summary()
        report = {"msh": str(scene.msh_path), "xdmf": str(xdmf), "from_cache": scene.from_cache,
                  "ranks": MPI.COMM_WORLD.size, "mesh": measured, "exact": exact}
        print(json_text.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
