"""The case schema: every shipped case validates; malformed cases fail with exit 2 naming the key."""
import textwrap

import pytest

from granflow import cli, schema
from granflow.case import CaseError, load_case

from conftest import CASES, ROOT, run_cli

ALL_CASES = sorted(CASES.glob("*.yaml"))


def test_shipped_cases_present():
    names = {p.stem for p in ALL_CASES}
    assert {"drum", "sdc", "adc", "drum_ding2001", "silo_funnel", "silo_mass", "tall_silo_funnel",
            "tall_silo_mass"} <= names


@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
def test_shipped_case_checks(path, capsys):
    assert cli.main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "scene:" in out and "family:" in out and f"name: {path.stem}" in out


def test_defaults_filled_and_regime_defaults():
    case = load_case(CASES / "silo_mass.yaml")
    assert case.scene.geometry.hopper_half_angle == 15.0
    assert case.operation.outlet_rate == 1.5e-4
    assert case.scene.mesh.size == 0.004
    assert case.time.dt_min == schema.TIME["dt_min"].default
    assert "omega" in case.output.fields and "u_lab" not in case.output.fields
    drum = load_case(CASES / "drum.yaml")
    assert "omega" not in drum.output.fields and "u_lab" in drum.output.fields


def test_law_defaults():
    """The rheology law decides the temperature block and its own eta bounds, in one place (schema)."""
    thesis = load_case(CASES / "drum.yaml")
    assert thesis.physics.temperature and thesis.physics.rheology.eta_max == 1e5
    assert thesis.physics.rheology.eta_min == 1.0
    mu_I = load_case(CASES / "drum.yaml", ["physics.rheology.law=mu_I"])
    assert not mu_I.physics.temperature and "theta" not in mu_I.output.fields
    assert mu_I.physics.rheology.eta_max == 1e4 and mu_I.physics.rheology.eta_min == 0.03
    given = load_case(CASES / "drum.yaml", ["physics.rheology.law=mu_I", "physics.rheology.eta_max=3e4"])
    assert given.physics.rheology.eta_max == 3e4


@pytest.mark.parametrize("case_file,law,band", [("drum.yaml", "mu_I", 2.0), ("drum.yaml", "nonlocal_fluidity", 2.0),
                                                ("silo_funnel.yaml", "mu_I", 0.0),
                                                ("silo_funnel.yaml", "nonlocal_fluidity", 2.0)])
def test_interface_pressure_band_default(case_file, law, band):
    """null resolves by scene and law (docs/model.md, R2: mu_I 2-cycled in silos with the band floor,
    nonlocal_fluidity failed there without it); a value given is kept."""
    assert load_case(CASES / case_file, [f"physics.rheology.law={law}"]).physics.rheology.interface_pressure_band == band
    given = load_case(CASES / case_file, [f"physics.rheology.law={law}", "physics.rheology.interface_pressure_band=1"])
    assert given.physics.rheology.interface_pressure_band == 1.0


def test_override_sets_nested_value():
    case = load_case(CASES / "drum.yaml", ["scene.mesh.size=0.01", "operation.rotation_speed=1.2",
                                           "output.directory=/tmp/x"])
    assert case.scene.mesh.size == 0.01 and case.operation.rotation_speed == 1.2
    assert str(case.run_dir) == "/tmp/x"


def test_cli_override_on_check(capsys):
    assert cli.main(["check", str(CASES / "drum.yaml"), "--set", "scene.geometry.diameter=0.3"]) == 0
    assert "diameter: 0.3" in capsys.readouterr().out


DRUM = """
scene:
  family: drum
"""

# (name, YAML text or None for a missing file, overrides, key path expected in the message, words)
MALFORMED = [
    ("profile_fraction_out_of_range", DRUM + "output: {profile_fractions: [0.5, 1.2]}\n", [], "output.profile_fractions",
     "< 1"),
    ("profile_fractions_not_numbers", DRUM + "output: {profile_fractions: [mid]}\n", [], "output.profile_fractions",
     "a list of numbers"),
    ("unknown_top_key", DRUM + "materail: {density: 1500}\n", [], "materail", "did you mean 'material'"),
    ("unknown_nested_key", DRUM + "material: {densty: 1500}\n", [], "material.densty", "material.density"),
    ("wrong_type", DRUM + "material: {density: heavy}\n", [], "material.density", "a number"),
    ("negative_diameter", DRUM + "material: {diameter: -0.001}\n", [], "material.diameter", "> 0"),
    ("zero_diameter", DRUM + "material: {diameter: 0}\n", [], "material.diameter", "> 0"),
    ("fill_above_one", DRUM + "  geometry: {fill_fraction: 1.2}\n", [], "scene.geometry.fill_fraction", "< 1"),
    ("fill_zero", DRUM + "  geometry: {fill_fraction: 0.0}\n", [], "scene.geometry.fill_fraction", "> 0"),
    ("fine_not_finer", DRUM + "material: {fine_diameter: 0.002, coarse_diameter: 0.001}\n", [],
     "material.fine_diameter", "smaller"),
    ("hopper_angle_90", "scene: {family: silo, geometry: {hopper_half_angle: 95}}\n", [],
     "scene.geometry.hopper_half_angle", "<= 90"),
    ("side_walls_without_depth", DRUM + "material: {side_wall_friction: 0.4}\n", [], "operation.planar_depth",
     "required"),
    ("side_walls_axisymmetric", "scene: {family: silo, axisymmetric: true}\nmaterial: {side_wall_friction: 0.4}\n"
     "operation: {planar_depth: 0.005}\n", [], "material.side_wall_friction", "axisymmetric"),
    ("temperature_with_mu_I", DRUM + "physics: {temperature: true, rheology: {law: mu_I}}\n", [],
     "physics.temperature", "no granular temperature"),
    ("unknown_law", DRUM + "physics: {rheology: {law: bingham}}\n", [], "physics.rheology.law", "mu_I"),
    ("mu_2_below_mu_s", DRUM + "physics: {rheology: {law: mu_I, mu_s: 0.6, mu_2: 0.4}}\n", [],
     "physics.rheology.mu_2", "must exceed"),
    ("end_time_zero", DRUM + "time: {end_time: 0}\n", [], "time.end_time", "> 0"),
    ("unknown_closure", "scene: {family: silo}\nmaterial: {fine_diameter: 0.001, coarse_diameter: 0.002}\n"
     "physics: {segregation: true, segregation_params: {percolation: {law: hajra}}}\n", [],
     "physics.segregation_params.percolation.law", "cage_theory"),
    ("unknown_family", "scene: {family: hourglass}\n", [], "scene.family", "tall_silo"),
    ("missing_scene", "material: {density: 1500}\n", [], "scene", "missing"),
    ("missing_family", "scene: {geometry: {diameter: 0.2}}\n", [], "scene.family", "missing required"),
    ("yaml_syntax", "scene:\n  family: drum\n material: [1, 2\n", [], "", "line"),
    ("unreadable_file", None, [], "", "cannot read"),
    ("bool_wrong_type", DRUM + "physics: {flow: maybe}\n", [], "physics.flow", "true or false"),
    ("segregation_without_sizes", "scene: {family: silo}\nphysics: {segregation: true}\n", [],
     "material.fine_diameter", "required"),
    ("dt_order", DRUM + "time: {dt_initial: 1.0, dt_max: 0.1}\n", [], "time.dt_initial, time.dt_max", "dt_max"),
    ("dt_min_above_the_defaults", DRUM, ["time.dt_min=1"], "time.dt_min", "must not exceed time.dt_max"),
    ("dt_initial_below_dt_min", DRUM + "time: {dt_initial: 1.0e-9}\n", [], "time.dt_initial", "time.dt_min"),
    ("interval_below_dt_min", DRUM + "output: {interval: 1.0e-7}\n", [], "output.interval", "time.dt_min"),
    ("unknown_field", DRUM + "output: {fields: [u, vorticity]}\n", [], "output.fields", "vorticity"),
    ("tumbler_axisymmetric", DRUM + "  axisymmetric: true\n", [], "scene.axisymmetric", "planar"),
    ("omega_field_without_segregation", DRUM + "output: {fields: [u, omega]}\n", [], "output.fields",
     "segregation"),
    ("outlet_wider_than_silo", "scene: {family: silo, geometry: {outlet_width: 0.2}}\n", [],
     "scene.geometry.outlet_width", "smaller"),
    ("beverloo_outlet_below_k_d", "scene: {family: silo, geometry: {outlet_width: 0.002}}\nmaterial: "
     "{diameter: 0.0017}\noperation: {outlet_mode: beverloo}\n", [], "scene.geometry.outlet_width", "k d = 1.5 x"),
    ("free_outlet_below_k_d", "scene: {family: silo, geometry: {outlet_width: 0.002}}\nmaterial: "
     "{diameter: 0.0017}\noperation: {outlet_mode: free}\n", [], "scene.geometry.outlet_width", "stall criteria"),
    ("fill_above_top", "scene: {family: silo, geometry: {fill_level: 5.0}}\n", [],
     "scene.geometry.fill_level", "top"),
    ("bad_override", DRUM, ["material.density=light"], "material.density", "a number"),
    ("override_not_section", DRUM, ["scene.family.x=3"], "scene.family.x", "not a section"),
    ("section_not_mapping", DRUM + "time: 5\n", [], "time", "mapping"),
    ("upwind_factor_with_supg", "scene: {family: silo}\nmaterial: {fine_diameter: 0.001, coarse_diameter: 0.002}\n"
     "physics: {segregation: true, segregation_params: {stabilisation: supg, upwind_factor: 1.0, "
     "shear_diffusion: 0.042}}\n", [], "physics.segregation_params.upwind_factor", "no use"),
    ("supg_without_physical_diffusion", "scene: {family: silo}\nmaterial: {fine_diameter: 0.001, "
     "coarse_diameter: 0.002}\nphysics: {segregation: true, segregation_params: {stabilisation: supg}}\n", [],
     "physics.segregation_params.stabilisation", "physical diffusion"),
    ("shock_capturing_without_supg", "scene: {family: silo}\nmaterial: {fine_diameter: 0.001, coarse_diameter: "
     "0.002}\nphysics: {segregation: true, segregation_params: {shock_capturing: 1.0}}\n", [],
     "physics.segregation_params.shock_capturing", "supg"),
    ("lab_frame_double_cone", "scene: {family: sdc}\noperation: {frame: lab}\n", [], "operation.frame",
     "circular drum"),
    ("lab_frame_coriolis", DRUM + "operation: {frame: lab}\nphysics: {coriolis: true}\n", [], "physics.coriolis",
     "inertial"),
    ("fraction_without_segregation", DRUM + "physics: {segregation_params: {interface_transport: fraction}}\n", [],
     "physics.segregation_params.interface_transport", "segregation"),
]


@pytest.mark.parametrize("name,text,overrides,path,words", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_case(tmp_path, capsys, name, text, overrides, path, words):
    case_file = tmp_path / f"{name}.yaml"
    if text is not None:
        case_file.write_text(textwrap.dedent(text))
    with pytest.raises(CaseError) as err:
        load_case(case_file, overrides)
    message = str(err.value)
    assert message.startswith(str(case_file))
    assert err.value.path == path and (path == "" or f": {path}: " in message)
    assert words in message, message
    args = ["mesh", str(case_file), "--out", str(tmp_path / "out")]
    for o in overrides:
        args += ["--set", o]
    assert cli.main(args) == 2
    err_text = capsys.readouterr().err
    assert str(case_file) in err_text and path in err_text
    assert not (tmp_path / "out").exists()     # nothing written


def test_exit_status_from_console(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(DRUM + "material: {diameter: -1}\n")
    proc = run_cli(["check", bad], cwd=tmp_path, check=False)
    assert proc.returncode == 2
    assert "material.diameter" in proc.stderr and "> 0" in proc.stderr


def test_case_reference_is_generated():
    reference = (ROOT / "docs" / "case-reference.md").read_text()
    assert schema.markdown_reference() in reference, "run: granflow schema --readme docs/case-reference.md"


def test_exponent_without_dot_is_a_number(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(DRUM + "material: {air_viscosity: 1e-3, diameter: 9E-4}\n")
    case = load_case(f, ["physics.rheology.eta_max=2e5"])
    assert case.material.air_viscosity == 1e-3 and case.material.diameter == 9e-4
    assert case.physics.rheology.eta_max == 2e5


def test_compiler_chatter_is_filtered(caplog):
    """The form compiler's C builds log each gcc command at INFO through the root logger; the CLI keeps only
    the root logger's warnings (one filter however often main runs), named loggers untouched."""
    import logging

    cli.quiet_compilers()
    cli.quiet_compilers()
    root = logging.getLogger()
    assert root.filters.count(cli._warnings_only) == 1
    with caplog.at_level(logging.INFO):
        logging.info("x86_64-linux-gnu-gcc -shared libffcx_forms.o")
        logging.warning("a real warning")
        logging.getLogger("granflow.test").info("a named logger's info")
    messages = [r.getMessage() for r in caplog.records]
    assert "a real warning" in messages and "a named logger's info" in messages
    assert not any("gcc" in m for m in messages)


def test_yaml_aliases_duplicates_and_binary_files_are_refused(tmp_path):
    """A 'billion laughs' alias bomb inside a valid section is refused while parsing, in well under a
    second and without expanding it; duplicate keys and a binary file are errors naming the file."""
    import time

    bomb = tmp_path / "bomb.yaml"
    levels = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    levels += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 10)]
    bomb.write_text("scene:\n  family: drum\nsolver:\n  petsc_options:\n"
                    + "".join(f"    {line}\n" for line in levels))
    start = time.time()
    with pytest.raises(CaseError, match="alias"):
        load_case(bomb)
    assert time.time() - start < 1.0
    dup = tmp_path / "dup.yaml"
    dup.write_text("scene:\n  family: drum\n  mesh:\n    size: 0.01\n    size: 0.02\n")
    with pytest.raises(CaseError, match="duplicate key 'size'") as err:
        load_case(dup)
    assert str(dup) in str(err.value)
    binary = tmp_path / "case.yaml"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(CaseError, match="not a text"):
        load_case(binary)


@pytest.mark.parametrize("case_file,key", [("silo_funnel.yaml", "operation.rotation_speed=0.5"),
                                           ("drum.yaml", "operation.outlet_rate=1e-5"),
                                           ("drum.yaml", "output.samples=10"),
                                           ("drum.yaml", "operation.stop_when_sampled=true")])
def test_keys_of_the_other_scene_family_are_refused(case_file, key):
    with pytest.raises(CaseError, match="applies to") as err:
        load_case(CASES / case_file, [key])
    assert key.split("=")[0] in str(err.value)


def test_petsc_options_must_name_a_solver_object():
    with pytest.raises(CaseError, match="solver.petsc_options.snse_type"):
        load_case(CASES / "drum.yaml", ["solver.petsc_options.snse_type=newtonls"])
    with pytest.raises(CaseError, match="leading"):
        load_case(CASES / "drum.yaml", ["solver.petsc_options.-snes_type=newtonls"])
    load_case(CASES / "drum.yaml", ["solver.petsc_options.snes_linesearch_type=bt"])


@pytest.mark.parametrize("option, said", [("snes_type=newtonlss", "Unable to find requested SNES type newtonlss"),
                                          ("ksp_rtol=tight", "has no numeric value"),
                                          ("snes_monitor=true", "Unsupported viewer")])
def test_petsc_options_values_petsc_rejects_are_case_errors(option, said):
    """A value PETSc's objects reject when they read it is a case error naming the key and PETSc's reason,
    raised by the case check before any meshing (a run used to build the mesh and die in a PETSc
    traceback); the values the shipped cases use pass."""
    with pytest.raises(CaseError, match=f"solver.petsc_options.{option.split('=')[0]}: PETSc rejects") as err:
        load_case(CASES / "drum.yaml", [f"solver.petsc_options.{option}"])
    assert said in str(err.value)
    load_case(CASES / "drum.yaml", ["solver.petsc_options.snes_type=newtontr", "solver.petsc_options.ksp_rtol=1e-9",
                                    "solver.petsc_options.snes_monitor=ascii"])


@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
def test_a_resolved_case_reads_back(tmp_path, path):
    """A run's case.yaml (every key, defaults filled in) loads to the same case: reports and resumes read it."""
    case = load_case(path)
    written = tmp_path / "case.yaml"
    written.write_text(case.to_yaml())
    assert load_case(written).to_dict() == case.to_dict()


def test_a_planar_silo_must_state_its_depth():
    """No silent default: the depth sets every real volume, rate and mass of a planar silo."""
    with pytest.raises(CaseError, match="operation.planar_depth"):
        load_case(CASES / "silo_funnel.yaml", ["scene.axisymmetric=false"])
    load_case(CASES / "silo_funnel.yaml", ["scene.axisymmetric=false", "operation.planar_depth=0.05"])


def test_a_petsc_option_nothing_reads_is_reported(tmp_path):
    """A misspelled PETSc option with a valid prefix (PETSc ignores it silently) is named in a warning on
    stderr after the first step; a real one is not."""
    proc = run_cli(["run", CASES / "drum.yaml", "--out", tmp_path / "r", "--quiet", "--set", "time.end_time=0.01",
                    "--set", "scene.mesh.size=0.015", "--set", "scene.mesh.surface_size=null",
                    "--set", "solver.petsc_options.snes_linesarch_type=bt",
                    "--set", "solver.petsc_options.snes_linesearch_type=l2"], cwd=tmp_path)
    assert "solver.petsc_options.snes_linesarch_type" in proc.stderr
    assert "snes_linesearch_type:" not in proc.stderr and "petsc_options.snes_linesearch_type" not in proc.stderr


def test_inputs_that_raised_tracebacks_are_one_message_each(tmp_path):
    """A mapping nested 3000 deep, a 400-digit number, `schema --readme` on a missing file, a mesh size
    `run` refuses (check makes the same check), a case name that is a path: exit 2, one line naming the
    file and the key, no traceback."""
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "{b: " * 3000 + "1" + "}" * 3000)
    digits = "9" * 400
    cases = [(["check", deep], [str(deep), "nested too deeply"]),
             (["check", CASES / "drum.yaml", "--set", f"operation.rotation_speed={digits}"],
              ["operation.rotation_speed"]),
             (["check", CASES / "drum.yaml", "--set", f"solver.max_iterations={digits}"], ["solver.max_iterations"]),
             (["schema", "--readme", tmp_path / "missing.md"], ["missing.md", "No such file"]),
             (["check", CASES / "drum.yaml", "--set", "scene.mesh.size=1"], ["scene.mesh.size", "too coarse"]),
             (["check", CASES / "drum.yaml", "--set", "name=../elsewhere/run"], ["name", "without '/'"])]
    for args, words in cases:
        proc = run_cli(args, cwd=tmp_path, check=False)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert all(w in proc.stderr for w in words), (words, proc.stderr)


def test_measured_data_rows_are_checked_one_by_one(tmp_path):
    """A data CSV: a spreadsheet's byte-order mark is read past; a row of another length and an entry that
    is not a finite number are errors naming the row and the column."""
    from granflow.measured import read_columns

    path = tmp_path / "data.csv"
    path.write_text("\ufeff# made up for this test\nx,y\n0.1,1.0\n0.2,2.0\n", encoding="utf-8")
    data, source = read_columns(path, ("x", "y"))
    assert data == {"x": [0.1, 0.2], "y": [1.0, 2.0]} and source == "made up for this test"
    for body, words in (("0.1,1.0\n0.2\n", ["data row 2", "2 columns"]), ("0.1,nan\n", ["data row 1", "column y"]),
                        ("0.1,inf\n", ["finite"]), ("0.1,a lot\n", ["not a number"]), ("0.1,1,3\n", ["data row 1"])):
        path.write_text("# made up\nx,y\n" + body)
        with pytest.raises(ValueError) as err:
            read_columns(path, ("x", "y"))
        assert all(w in str(err.value) for w in words), (body, str(err.value))
