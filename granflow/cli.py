"""The `granflow` command: parses arguments and hands a validated Case to the right module."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import List, Optional

from .case import CaseError, load_case


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="granflow", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    def with_case(name: str, help_: str) -> argparse.ArgumentParser:
        sp = sub.add_parser(name, help=help_, description=help_)
        sp.add_argument("case", help="case YAML file")
        sp.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                        help="override a case value (repeatable), e.g. --set scene.mesh.size=0.01")
        return sp

    with_case("check", "validate a case and print it resolved, defaults filled in")
    sp = with_case("mesh", "build the scene mesh, write .msh and XDMF (with tags), report its measures")
    sp.add_argument("--out", default=None, help="output folder (default meshes/<case name>/)")
    sub.add_parser("schema", help="print the case reference (Markdown) generated from the schema")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "schema":
            from .schema import markdown_reference
            sys.stdout.write(markdown_reference())
            return 0
        case = load_case(args.case, args.overrides)
    except CaseError as exc:
        print(f"granflow: error: {exc}", file=sys.stderr)
        return 2
    if args.command == "check":
        sys.stdout.write(case.to_yaml())
        return 0
    if args.command == "mesh":
        return _mesh(case, args.out)
    return 1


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
        print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
