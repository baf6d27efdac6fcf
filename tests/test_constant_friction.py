"""The constant-friction law (R3, rheology_laws/constant_friction.py), the law that shows a rheology law is
one module: the case schema lists it and resolves its defaults from it, and its viscosity reproduces the
exact creep of a layer below its angle of repose."""
import math

import numpy as np
import pytest

from granflow import rheology_laws, schema
from granflow.case import CaseError, load_case

from chute import D, G, RHO, RHO_A, relative_error, solve_chute


def test_the_law_is_registered_from_its_module_alone(tmp_path):
    """The schema's choices, the derived defaults (no temperature or fluidity block, the law's viscosity
    bounds and Nitsche viscosity) and a heap's repose friction all come from the registered object."""
    law = rheology_laws.law("constant_friction")
    assert "constant_friction" in schema.RHEOLOGY["law"].choices
    path = tmp_path / "c.yaml"
    path.write_text("scene: {family: drum}\nphysics: {rheology: {law: constant_friction, mu_s: 0.5}}\n")
    case = load_case(path)
    assert case.physics.temperature is False and case.physics.fluidity is False
    assert case.physics.rheology.eta_max == law.defaults["eta_max"]
    assert case.solver.nitsche_viscosity == law.nitsche_viscosity
    assert law.repose_friction(case) == 0.5
    path.write_text("scene: {family: drum}\nphysics: {temperature: true, rheology: {law: constant_friction}}\n")
    with pytest.raises(CaseError, match="physics.temperature.*has no granular temperature"):
        load_case(path)


def test_a_layer_below_its_repose_angle_creeps_as_the_capped_viscosity_says():
    """A layer h deep on a plane at zeta < atan(mu_s): the shear stress is tau = p tan(zeta) (statics), so
    tau = eta gamma_dot with eta = 1/(1/eta_max + gamma_dot/(mu_s p)) gives the exact creep
    gamma_dot = tau / (eta_max (1 - tan(zeta)/mu_s)), linear in depth: u = u_slip + a (h y - y^2/2),
    a quadratic that P2 holds exactly. Tolerance 1e-6 of the profile (L2), set before measuring: the
    pressure and shear-rate floors of the chute (1e-4 Pa, 1e-4 1/s) change eta only within microns of the
    free surface. With mu_2 in place of mu_s (a wrong friction) the creep is 2x off."""
    zeta, h, mu_s, eta_max, slip = math.radians(15.0), 0.02, 0.38, 100.0, 2.0
    weight = (RHO - RHO_A) * G * math.cos(zeta)
    a = weight * math.tan(zeta) / (eta_max * (1.0 - math.tan(zeta) / mu_s))       # gamma_dot = a (h - y)
    ys = np.linspace(0.0, h, 2001)
    profile = slip * D * a * h + a * (h * ys - 0.5 * ys * ys)
    rheology = {"law": "constant_friction", "mu_s": mu_s, "mu_2": 0.64, "eta_max": eta_max, "eta_min": 0.0}
    model = solve_chute(4, zeta, h, slip, rheology, ys, profile)
    error = relative_error(model, ys, profile)
    print(f"constant-friction creep: relative L2 error {error:.2e}")
    assert error < 1e-6
