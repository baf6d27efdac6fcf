"""YAML case file -> validated, resolved Case.

Every check runs before anything is meshed or solved. A problem raises CaseError with the file, the
key path and what is allowed; the CLI prints it and exits with status 2.
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import json
import math
import re
import reprlib
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional

import yaml

from . import outlet_modes, rheology_laws, schema
from .geometry import MIN_CELLS, cell_estimate, scene_outline
from .geometry import family as geometry_family
from .measured import read_columns
from .petsc_options import rejected      # its petsc4py is loaded only for a case that sets options
from .schema import Param


class CaseLoader(yaml.SafeLoader):
    """YAML loader that reads 1e-3 as a number (YAML 1.2); PyYAML's 1.1 rules need 1.0e-3. A case file
    has no use for aliases (*name), which also make "billion laughs" files that expand exponentially:
    they are refused while parsing, as are duplicate keys (the second would silently win)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, f"YAML alias *{event.anchor} found: aliases are not "
                                              "allowed in a case file (write the value out)", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


CaseLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def parse_yaml(text: str):
    return yaml.load(text, Loader=CaseLoader)


class CaseError(ValueError):
    """A case that cannot be run: names the file, the key path and what is allowed."""

    def __init__(self, source: str, path: str, message: str):
        self.source, self.path, self.message = source, path, message
        where = f"{source}: {path}: " if path else f"{source}: "
        super().__init__(where + message)


class Section:
    """A resolved case section, frozen: its keys read as attributes (case.scene.mesh.size) and, as from a
    mapping, by name (section["size"], "size" in section). Each section is a frozen dataclass made from its
    schema table (section_type), typed from the parameters' kinds."""

    __slots__ = ()

    def keys(self) -> List[str]:
        return [f.name for f in dataclasses.fields(self)]

    def items(self):
        return [(k, getattr(self, k)) for k in self.keys()]

    def __getitem__(self, key: str):
        if key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)

    def __contains__(self, key) -> bool:
        return key in self.keys()

    def get(self, key: str, default=None):
        return getattr(self, key) if key in self.keys() else default

    def to_dict(self) -> Dict[str, Any]:
        return {k: (v.to_dict() if isinstance(v, Section) else copy.deepcopy(v)) for k, v in self.items()}


class CaseMeasures:
    """What a case says beyond its keys (the equipment, the bed's omega, the run folder, the mesh's hash):
    shared by the frozen case and the draft that case.resolve checks."""

    __slots__ = ()

    @property
    def equipment(self) -> str:
        """'tumbler' or 'silo': the family's, or a user geometry's scene.geometry.equipment."""
        return equipment(self.scene.family, self.scene.geometry)

    @property
    def is_tumbler(self) -> bool:
        return self.equipment == "tumbler"

    @property
    def is_silo(self) -> bool:
        return self.equipment == "silo"

    @property
    def bed_omega(self) -> float:
        """The mean fines fraction of the bed: the feed's after a fill stage, else the initial omega0 (the
        reference of the samples' normalised fractions, variance and mixing index)."""
        if "fill" in self.operation.stages:
            return self.operation.fill_omega
        return self.physics.segregation_params.omega0

    @property
    def run_dir(self) -> Path:
        return Path(self.output.directory or Path("runs") / self.name)

    def scene_hash(self) -> str:
        """Hash of everything that determines the mesh (the mesh cache key): the scene section and, for a
        user geometry, the file's content."""
        text = json.dumps(self.scene.to_dict(), sort_keys=True)
        if self.scene.family == "gmsh":
            text += hashlib.sha1(Path(self.scene.geometry.file).read_bytes()).hexdigest()
        return hashlib.sha1(text.encode()).hexdigest()[:12]


class Case(Section, CaseMeasures):
    """The resolved case: every schema key present, defaults filled in, values checked, nothing changeable
    (its type is made from schema.ROOT by section_type)."""

    __slots__ = ()

    def to_dict(self) -> Dict[str, Any]:
        out = super().to_dict()
        out.pop("source")           # where the case was read from, not a case key
        return out

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)


class ReadRecord:
    """A case as the code reads it, with a record of which keys it read: `view` stands in for the case (its
    sections too) and every key read through it, by attribute or by name, is added to `keys` as its dotted
    path. Reading a section whole (items, to_dict) counts every key under it as read. `granflow fit` builds
    the model through it to learn whether the case's active laws read the constant to calibrate."""

    def __init__(self, case: Section):
        self.keys: set = set()
        self.view = _Reading(case, "", self.keys)


class _Reading:
    __slots__ = ("_section", "_prefix", "_keys")

    def __init__(self, section, prefix: str, keys: set):
        object.__setattr__(self, "_section", section)
        object.__setattr__(self, "_prefix", prefix)
        object.__setattr__(self, "_keys", keys)

    def _read(self, key: str, value):
        path = self._prefix + key
        if isinstance(value, Section):
            return _Reading(value, path + ".", self._keys)
        if key in self._section.keys():
            self._keys.add(path)
        return value

    def __getattr__(self, key):
        return self._read(key, getattr(self._section, key))

    def __getitem__(self, key):
        return self._read(key, self._section[key])

    def get(self, key, default=None):
        return self._read(key, self._section.get(key, default)) if key in self._section else default

    def __contains__(self, key) -> bool:
        return key in self._section

    def keys(self):
        return self._section.keys()

    def _all(self):
        self._keys.update(self._prefix + k for k in _flat(self._section.to_dict()))

    def items(self):
        self._all()
        return self._section.items()

    def to_dict(self):
        self._all()
        return self._section.to_dict()


class Draft(dict):
    """A section while case.resolve checks it and fills in the defaults that depend on other keys: a
    mutable dict whose keys also read as attributes. freeze() turns the finished draft into Sections."""

    def __getattr__(self, key):
        try:
            return self[key]
        except KeyError as exc:
            raise AttributeError(key) from exc


class CaseDraft(Draft, CaseMeasures):
    """The whole case as a Draft."""


KIND_TYPES = {"float": float, "int": int, "bool": bool, "str": str, "list": List[str], "floats": List[float],
              "mapping": Dict[str, Any]}
_SECTION_TYPES: Dict[Any, type] = {}


def section_type(name: str, table: Dict[str, Any], geometry: Dict[str, Param], base=Section) -> type:
    """The frozen dataclass of a schema table: one field per key, typed from its Param's kind (Optional
    where null is allowed), a subsection's field typed by its own section type."""
    fields = []
    for key, spec in table.items():
        if isinstance(spec, dict) or spec == "GEOMETRY":
            sub = spec if isinstance(spec, dict) else geometry
            kind = section_type(f"{name}_{key}", sub, geometry)
        else:
            kind = KIND_TYPES[spec.kind]
            if spec.optional or spec.default is None:
                kind = Optional[kind]
        fields.append((key, kind))
    signature = (name, base, tuple((k, str(t)) for k, t in fields))
    made = _SECTION_TYPES.get(signature)
    if made is None:
        extra = [("source", str, dataclasses.field(default="<case>"))] if base is Case else []
        made = dataclasses.make_dataclass(name.title().replace("_", ""), fields + extra, bases=(base,),
                                          frozen=True, eq=True)
        _SECTION_TYPES[signature] = made
    return made


def freeze(draft: Dict[str, Any], table: Dict[str, Any], geometry: Dict[str, Param], name: str = "case",
           base=Section, **extra) -> Section:
    """The frozen section of a resolved draft (a nested dict of checked values) for its schema table."""
    values = {}
    for key, spec in table.items():
        if isinstance(spec, dict) or spec == "GEOMETRY":
            values[key] = freeze(draft[key], spec if isinstance(spec, dict) else geometry, geometry, f"{name}_{key}")
        else:
            values[key] = draft[key]
    return section_type(name, table, geometry, base)(**values, **extra)


# --------------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------------
TOO_DEEP = "the YAML is nested too deeply to be a case (a case is sections of a few levels)"


def load_case(path: str | Path, overrides: Iterable[str] = ()) -> Case:
    """Read, override (`key.path=value` strings) and validate a case file."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise CaseError(source, "", f"cannot read the case file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise CaseError(source, "", "not a text (UTF-8) file: a case is a YAML text file") from None
    try:
        raw = parse_yaml(text)
    except RecursionError:
        raise CaseError(source, "", TOO_DEEP) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise CaseError(source, "", f"YAML syntax error{where}: {problem}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise CaseError(source, "", "the case must be a mapping of sections (scene, material, ...)")
    apply_overrides(raw, overrides, source)
    raw.setdefault("name", path.stem)
    try:
        return resolve(raw, source)
    except RecursionError:
        raise CaseError(source, "", TOO_DEEP) from None


# What a resumed run may change: when it ends, what it writes and when it stops. Everything else (the scene,
# the material, the physics, the solver, the steps) stays as the checkpoint was computed with.
CONTINUATION_KEYS = ("time.end_time", "output.", "operation.stop_fraction", "operation.stop_when_sampled",
                     "operation.stall_fraction", "operation.stall_window")


def _flat(d: Dict[str, Any], prefix: str = "") -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def resume_case(run_dir: str | Path, case_file: Optional[str | Path] = None, overrides: Iterable[str] = ()) -> Case:
    """The case a resumed run continues: the run folder's case.yaml (the case as it was run, its overrides
    included), or `case_file`, with `overrides`. A CaseError where it changes anything outside
    CONTINUATION_KEYS, naming each such key with its value in the run and the new one."""
    saved = Path(run_dir) / "case.yaml"
    if not saved.is_file():
        raise CaseError(str(run_dir), "", "nothing to resume: no checkpoint and no case.yaml (not a granflow run "
                        "folder)")
    ran = load_case(saved)
    overrides = list(overrides)
    case = ran if case_file is None and not overrides else load_case(case_file or saved, overrides)
    before, after = _flat(ran.to_dict()), _flat(case.to_dict())
    changed = [k for k in sorted(set(before) | set(after)) if before.get(k) != after.get(k)
               and not any(k == c or (c.endswith(".") and k.startswith(c)) for c in CONTINUATION_KEYS)]
    if changed:
        listed = "; ".join(f"{k} {before.get(k)!r} in the run, {after.get(k)!r} now" for k in changed)
        raise CaseError(case.source, changed[0], f"a resume continues the run as it was started and may change "
                        f"only {', '.join(CONTINUATION_KEYS)}; this changes {listed}. Start a new run (--out) "
                        "for that")
    return case


def apply_overrides(raw: Dict[str, Any], overrides: Iterable[str], source: str) -> None:
    """Apply `--set key.path=value` overrides in place; values are parsed as YAML scalars."""
    for item in overrides:
        if "=" not in item:
            raise CaseError(source, item, "an override must read key.path=value")
        key, value = item.split("=", 1)
        keys = key.strip().split(".")
        try:
            parsed = parse_yaml(value) if value.strip() else None
        except yaml.YAMLError:
            parsed = value
        node = raw
        for k in keys[:-1]:
            if node.get(k) is None:
                node[k] = {}
            if not isinstance(node[k], dict):
                raise CaseError(source, key, f"'{k}' is not a section")
            node = node[k]
        node[keys[-1]] = parsed


def resolve(raw: Dict[str, Any], source: str = "<case>") -> Case:
    """Validate `raw` against the schema and fill in defaults."""
    scene_raw = raw.get("scene")
    if not isinstance(scene_raw, dict):
        raise CaseError(source, "scene", "missing required section (needs at least scene.family: "
                        + "one of " + ", ".join(schema.FAMILIES) + ")")
    family = _check_value(source, "scene.family", scene_raw.get("family", None), schema.SCENE["family"])
    regime = _check_value(source, "scene.regime", scene_raw.get("regime", None), schema.SCENE["regime"])
    geometry = schema.geometry_table(family, regime)
    case = CaseDraft(_resolve_table(source, "", raw, schema.ROOT, geometry))
    _check_family_keys(source, "", raw, schema.ROOT, case)
    _derived_defaults(case)
    _cross_checks(case, source, set(_flat(raw)))
    return freeze(case, schema.ROOT, geometry, base=Case, source=source)


def _resolve_table(source: str, prefix: str, raw: Any, table: Dict[str, Any],
                   geometry: Dict[str, Param]) -> Draft:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise CaseError(source, prefix.rstrip("."), f"must be a section (mapping), got {_kind(raw)}")
    for key in raw:
        if key not in table:
            hint = difflib.get_close_matches(str(key), list(table), n=1, cutoff=0.5)
            suggestion = f"; did you mean '{prefix}{hint[0]}'?" if hint else ""
            raise CaseError(source, f"{prefix}{key}", "unknown key" + suggestion
                            + " Allowed here: " + ", ".join(table))
    out = Draft()
    for key, spec in table.items():
        path = f"{prefix}{key}"
        value = raw.get(key)
        if isinstance(spec, dict):
            out[key] = _resolve_table(source, path + ".", value, spec, geometry)
        elif spec == "GEOMETRY":
            out[key] = _resolve_table(source, path + ".", value, geometry, geometry)
        else:
            out[key] = _check_value(source, path, value if key in raw else None, spec,
                                    given=key in raw)
    return out


def equipment(family: str, geometry) -> str:
    """'tumbler' or 'silo' for a scene family (a user geometry, family gmsh, states its equipment)."""
    return geometry_family(family).equipment_of(geometry)


FAMILY_PREFIXES = {"tumblers:": "tumbler", "silos:": "silo"}


def _check_family_keys(source: str, prefix: str, raw: Any, table: Dict[str, Any], case: "CaseDraft") -> None:
    """A key given for the other kind of equipment (rotation_speed on a silo, outlet_rate on a drum) would be
    silently ignored: refuse it. The schema marks such keys by their description's "tumblers:" or "silos:".
    A key at its default is not refused: a resolved case (a run's case.yaml) lists every key."""
    if not isinstance(raw, dict):
        return
    if table == "GEOMETRY":
        table = schema.geometry_table(case.scene.family, case.scene.regime)
    for key, value in raw.items():
        spec = table.get(key)
        if isinstance(spec, dict) or spec == "GEOMETRY":
            _check_family_keys(source, f"{prefix}{key}.", value, spec, case)
        elif isinstance(spec, Param):
            for marker, kind in FAMILY_PREFIXES.items():
                if spec.doc.startswith(marker) and case.equipment != kind and value != spec.default:
                    raise CaseError(source, f"{prefix}{key}", f"applies to {marker[:-1]} only, and the scene "
                                    f"(scene.family {case.scene.family}) is a {case.equipment}: remove it")


def _short(value: Any) -> str:
    """A bounded repr for messages (a huge value must not be printed whole)."""
    r = reprlib.Repr()
    r.maxstring, r.maxother, r.maxlevel, r.maxdict, r.maxlist = 60, 60, 2, 4, 4
    return r.repr(value)


def _kind(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
            dict: "a mapping", type(None): "null"}.get(type(value), type(value).__name__)


def _check_value(source: str, path: str, value: Any, p: Param, given: bool = True) -> Any:
    if value is None:
        if p.required:
            raise CaseError(source, path, f"missing required key; allowed: {p.allowed()}")
        if given and not p.optional and p.default is not None:
            raise CaseError(source, path, f"must not be null; allowed: {p.allowed()}")
        return copy.deepcopy(p.default)
    bad = CaseError(source, path, f"got {_kind(value)} {_short(value)}; allowed: {p.allowed()}")
    if p.kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        try:
            value = float(value)
        except OverflowError:           # an integer of hundreds of digits
            raise bad from None
        if not math.isfinite(value):
            raise bad
    elif p.kind == "int":
        # a count PETSc and numpy take as a 64-bit integer
        if isinstance(value, bool) or not isinstance(value, int) or abs(value) >= 2 ** 63:
            raise bad
    elif p.kind == "bool":
        if not isinstance(value, bool):
            raise bad
    elif p.kind == "str":
        if not isinstance(value, str):
            raise bad
        if p.choices is not None and value not in p.choices:
            hint = difflib.get_close_matches(value, p.choices, n=1, cutoff=0.5)
            raise CaseError(source, path, f"unknown value {value!r}"
                            + (f" (did you mean {hint[0]!r}?)" if hint else "")
                            + f"; allowed: {p.allowed()}")
        return value
    elif p.kind == "list":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise bad
        for v in value:
            if p.choices is not None and v not in p.choices:
                raise CaseError(source, path, f"unknown entry {v!r}; allowed: {p.allowed()}")
        return list(value)
    elif p.kind == "mapping":
        if not isinstance(value, dict):
            raise bad
        return dict(value)
    elif p.kind == "floats":
        if not isinstance(value, list) or not value or \
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value) or \
                not all(isinstance(v, float) or abs(v) < 2 ** 1023 for v in value):
            raise bad
        for v in value:
            _check_range(source, path, float(v), p)
        return [float(v) for v in value]
    _check_range(source, path, value, p)
    return value


def _check_range(source: str, path: str, value: Any, p: Param) -> None:
    if p.gt is not None and not value > p.gt or p.ge is not None and not value >= p.ge \
            or p.lt is not None and not value < p.lt or p.le is not None and not value <= p.le:
        raise CaseError(source, path, f"value {value!r} out of range; allowed: {p.allowed()}")


# --------------------------------------------------------------------------------------------------
# Checks across keys
# --------------------------------------------------------------------------------------------------
def _check_stages(case: CaseDraft, fail) -> None:
    """operation.stages: each at most once, in the order fill, rest, discharge, silos only; a fill stage
    needs its feed (fill_rate, fill_width) inside the silo, and nothing of a fill is given without one."""
    op, sc = case.operation, case.scene
    g = sc.geometry
    stages, order = op.stages, schema.OPERATION["stages"].choices
    if not stages or len(set(stages)) != len(stages) or [s for s in order if s in stages] != stages:
        fail("operation.stages", f"got {stages!r}: one or more of {', '.join(order)}, each once and in that order")
    if stages != ["discharge"] and not case.is_silo:
        fail("operation.stages", "stages are a silo's (fill, rest, discharge); a tumbler turns from the start: "
             "remove operation.stages")
    if "fill" not in stages:
        for key in ("fill_rate", "fill_width"):
            if op[key] is not None:
                fail(f"operation.{key}", "belongs to a fill stage: add 'fill' to operation.stages, or remove it")
        return
    if not geometry_family(sc.family).fill_stage:
        fail("operation.stages", f"a fill stage is built for the silo families ({', '.join(schema.SILOS)}) so far; "
             f"family {sc.family!r} starts filled")
    for key, what in (("fill_rate", "the granular volume fed per second, a number > 0 (m^3/s)"),
                      ("fill_width", "the width (planar) or diameter (axisymmetric) of the feed, a number > 0 (m)")):
        if op[key] is None:
            fail(f"operation.{key}", f"required with a fill stage: {what}")
    radius = 0.5 * g.diameter
    if sc.axisymmetric:
        if op.fill_centre != 0.0:
            fail("operation.fill_centre", "an axisymmetric silo's feed is on the axis: must be 0")
        if 0.5 * op.fill_width >= radius:
            fail("operation.fill_width", f"must be smaller than the diameter ({g.diameter:g} m)")
    elif abs(op.fill_centre) + 0.5 * op.fill_width >= radius:
        fail("operation.fill_width", f"the feed [{op.fill_centre - 0.5 * op.fill_width:g}, "
             f"{op.fill_centre + 0.5 * op.fill_width:g}] m must lie inside the silo, |x| < {radius:g} m")


def _derived_defaults(case: CaseDraft) -> None:
    """The defaults that depend on other keys, all here: a silo family's regime (funnel) and its outlet
    rate; the blocks and viscosity bounds of the rheology law; the interface-band pressure floor; the
    family's mesh size and the interface thickness from it; the output fields the blocks can produce; a
    fill stage's feed composition (the bed's omega0)."""
    sc, op, ph = case.scene, case.operation, case.physics
    rh = ph.rheology
    if geometry_family(sc.family).regime_defaults:
        if sc.regime is None:
            sc["regime"] = "funnel"
        if op.outlet_rate is None:
            op["outlet_rate"] = schema.DEFAULT_OUTLET_RATE[sc.regime]
    law = rheology_laws.law(rh.law)
    for block in rheology_laws.BLOCK_FIELDS:
        if ph[block] is None:
            ph[block] = law.block == block and ph.flow
    for key, value in law.defaults.items():
        if rh[key] is None:
            rh[key] = value
    if rh.interface_pressure_band is None:
        # mu_I in silos: the band floor made Newton 2-cycle at the wall's contact line (schema source)
        rh["interface_pressure_band"] = 2.0 if case.is_tumbler else law.silo_interface_band
    if case.solver.nitsche_viscosity is None:
        case.solver["nitsche_viscosity"] = law.nitsche_viscosity
    if sc.mesh.size is None and sc.family in schema.MESH_SIZE_DEFAULTS:     # a user geometry must state it
        sc.mesh["size"] = schema.MESH_SIZE_DEFAULTS[sc.family]
    if ph.interface_params.thickness is None and sc.mesh.size is not None:
        ph.interface_params["thickness"] = 0.5 * sc.mesh.size         # eps_phi: half the bulk element size
    if case.output.fields is None:
        case.output["fields"] = available_fields(case)
    if "fill" in op.stages and op.fill_omega is None:
        op["fill_omega"] = ph.segregation_params.omega0


def _cross_checks(case: CaseDraft, source: str, given: Optional[set] = None) -> None:
    """given: the dotted keys the case file and --set gave (a conflict is blamed on those, not on defaults)."""
    def fail(path: str, message: str):
        raise CaseError(source, path, message)

    def blame(*keys: str) -> str:
        """The keys of a violated relation that the user gave (all of them if none was given)."""
        mine = [k for k in keys if given is None or k in given]
        return ", ".join(mine or keys)

    sc, name = case.scene, case.name
    if not name or name in (".", "..") or any(c in name for c in "/\\\0"):
        fail("name", f"{name!r}: the run folder's name (runs/<name>/), a plain file name without '/'")
    _check_petsc_options(case, fail)
    geometry_family(sc.family).check(case, fail, lambda key, name: named_file(source, key, name))
    if case.is_silo:
        outlet_modes.of(case).check(case, scene_outline(case), fail)
    _check_stages(case, fail)
    _check_material_and_physics(case, fail)
    t = case.time
    if not t.dt_min <= t.dt_max:
        fail(blame("time.dt_min", "time.dt_max"), f"time.dt_min ({t.dt_min:g} s) must not exceed time.dt_max "
             f"({t.dt_max:g} s)")
    if not t.dt_min <= t.dt_initial <= t.dt_max:
        low = t.dt_initial < t.dt_min
        fail(blame("time.dt_initial", "time.dt_min" if low else "time.dt_max"),
             f"must satisfy time.dt_min ({t.dt_min:g} s) <= time.dt_initial ({t.dt_initial:g} s) <= time.dt_max "
             f"({t.dt_max:g} s)")
    _check_output(case, source, fail)


def _check_output(case: CaseDraft, source: str, fail) -> None:
    """output: the interval against the smallest step, the fields the blocks can make, the measured data file."""
    t, ph = case.time, case.physics
    if case.output.interval < t.dt_min:
        fail("output.interval", f"must be at least time.dt_min ({t.dt_min:g} s): a step is never longer than the "
             "output interval")
    needs_segregation = {"omega", "fines", "mean_diameter"} & set(case.output.fields)
    if needs_segregation and not ph.segregation:
        fail("output.fields", f"{sorted(needs_segregation)} need physics.segregation: true")
    if "u_lab" in case.output.fields and not case.is_tumbler:
        fail("output.fields", "'u_lab' is the tumbler lab-frame velocity; silos have none")
    if not ph.interface and "phi" in case.output.fields:
        fail("output.fields", "'phi' needs physics.interface: true")
    if case.output.data is not None:
        data = named_file(source, "output.data", case.output.data)
        columns = (("fraction_discharged", "normalized_fines_fraction") if case.is_silo
                   else ("fraction", "depth", "u_parallel"))
        try:
            read_columns(data, columns)
        except (KeyError, ValueError) as exc:
            fail("output.data", str(exc).strip("'\""))
        case.output["data"] = str(data)


def _check_petsc_options(case: CaseDraft, fail) -> None:
    """solver.petsc_options: each names an object granflow builds, and PETSc accepts its value."""
    for key in case.solver.petsc_options:
        # PETSc ignores an option no object reads, silently: at least the object it is for must be named
        if not str(key).startswith(schema.PETSC_OPTION_PREFIXES) or str(key).startswith("-"):
            fail(f"solver.petsc_options.{key}", "not an option of the solver's PETSc objects: names start with "
                 + ", ".join(schema.PETSC_OPTION_PREFIXES) + " (without the leading '-'); PETSc would ignore "
                 "it silently")
    if case.solver.petsc_options:
        for key, message in rejected(case.solver.petsc_options).items():
            fail(f"solver.petsc_options.{key}", f"PETSc rejects the value {case.solver.petsc_options[key]!r}: "
                 f"{message}")


def _check_material_and_physics(case: CaseDraft, fail) -> None:
    """The grains, the blocks and the law: two sizes for segregation, the blocks each block needs, the
    rheology law's own checks (rheology_laws/), side walls and planar depths, a silo's free surface."""
    sc, mat, ph = case.scene, case.material, case.physics
    if mat.fine_diameter is not None and mat.coarse_diameter is not None \
            and mat.fine_diameter >= mat.coarse_diameter:
        fail("material.fine_diameter", f"d_f = {mat.fine_diameter:g} m must be smaller than "
             f"material.coarse_diameter d_c = {mat.coarse_diameter:g} m")
    if ph.segregation:
        for key in ("fine_diameter", "coarse_diameter"):
            if mat[key] is None:
                fail(f"material.{key}", "required when physics.segregation is true (a number > 0)")
        if not ph.flow:
            fail("physics.segregation", "needs physics.flow (the shear rate drives percolation)")
    elif mat.mixture_diameter:
        fail("material.mixture_diameter", "needs physics.segregation: true (no omega field otherwise)")
    seg = ph.segregation_params
    if ph.segregation and seg.stabilisation == "supg" and seg.diffusivity == 0 and seg.shear_diffusion == 0:
        fail("physics.segregation_params.stabilisation", "supg needs a physical diffusion to act against "
             "(physics.segregation_params.shear_diffusion or diffusivity > 0): without one the fines under- and "
             "overshoot past the admissibility bound within the first second; or use streamline_diffusion")
    if seg.stabilisation == "supg" and seg.upwind_factor != schema.SEGREGATION["upwind_factor"].default:
        fail("physics.segregation_params.upwind_factor", "sets the streamline_diffusion stabilisation; with "
             "stabilisation supg it has no use: remove it, or choose stabilisation streamline_diffusion")
    if seg.shock_capturing > 0 and seg.stabilisation != "supg":
        fail("physics.segregation_params.shock_capturing", "is a term of the supg stabilisation (S1dc); with "
             "streamline_diffusion it has no use: remove it, or choose stabilisation supg")
    if seg.interface_transport == "fraction" and not (ph.segregation and ph.interface):
        fail("physics.segregation_params.interface_transport", "fraction sets how the fines ride on the level "
             "set; it needs physics.segregation and physics.interface true: remove it")
    rheology_laws.check_case(case, fail)
    if ph.temperature and not ph.flow:
        fail("physics.temperature", "needs physics.flow: true")
    if mat.side_wall_friction is not None:
        if case.is_silo and sc.axisymmetric:
            fail("material.side_wall_friction", "acts across the depth of a planar (quasi-2D) cell; an "
                 "axisymmetric silo has no front and back walls")
        if case.operation.planar_depth is None:
            fail("operation.planar_depth", "required with material.side_wall_friction: the cell depth W "
                 "(a number > 0, m) across which the walls' friction acts")
    if case.is_silo and not sc.axisymmetric and case.operation.planar_depth is None:
        fail("operation.planar_depth", "required for a planar silo: the cell depth (m) that volumes, rates and "
             "masses are per (the outlet log and balances are real masses); or scene.axisymmetric: true")
    if case.is_silo and not ph.interface:
        fail("physics.interface", "a discharging silo has a moving free surface: must be true")


def named_file(source: str, key: str, name: str) -> Path:
    """The file a case's key names: as given (from the working folder), or else relative to the case file's
    folder. A folder, or no file at either place, is an error naming the key and the places looked at."""
    path = Path(name)
    places = [path] if path.is_absolute() else [path, Path(source).parent / path]
    found = next((p for p in places if p.is_file()), None)
    if found is not None:
        return found
    if any(p.is_dir() for p in places):
        raise CaseError(source, key, f"{name!r} is a folder, not a file")
    raise CaseError(source, key, f"no such file {name!r} (looked for {' and '.join(str(p) for p in places)})")


def check_mesh_size(case) -> int:
    """Refuse, before any meshing, a mesh whose estimated cell count is below MIN_CELLS or above
    scene.mesh.max_cells; returns the estimate."""
    n = cell_estimate(scene_outline(case), case.scene.mesh)
    limit = case.scene.mesh.max_cells
    if n < MIN_CELLS:
        raise CaseError(case.source, "scene.mesh.size", f"about {n} cells (estimated from the sizes) is too "
                        f"coarse to resolve anything; at least {MIN_CELLS}: use a smaller size")
    if n > limit:
        raise CaseError(case.source, "scene.mesh", f"about {n:,} cells (estimated from the sizes) is more than "
                        f"scene.mesh.max_cells = {limit:,}: use larger sizes, or raise max_cells if you mean it")
    return n


def available_fields(case: Case) -> List[str]:
    """The output fields the case's active blocks can produce."""
    ph = case.physics
    fields = ["u"] + (["u_lab"] if case.is_tumbler else []) + ["p"]
    fields += ["theta"] if ph.temperature else []
    fields += ["fluidity"] if ph.fluidity else []
    fields += ["phi"] if ph.interface else []
    fields += ["eta", "shear_rate", "inertial_number"]
    fields += ["omega", "fines", "mean_diameter"] if ph.segregation else []
    return fields
