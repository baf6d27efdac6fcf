"""The case schema: every parameter of granflow with its type, default, unit, allowed range and source.

This module is the single source of truth for parameters. `case.py` validates YAML against it, the
physics modules read values from the resolved Case, and `granflow schema --markdown` generates the
case reference (docs/case-reference.md) from it, so documentation cannot drift from the code.

Where a default is not from the thesis, its `source` says "assumption" and why; where it was set by
measuring, the measurement is in docs/calibration.md, which the source names.
"""
from __future__ import annotations

from typing import Any, Dict, Optional

from . import geometry, outlet_modes, rheology_laws
from .param import B, F, I, Param, S  # noqa: F401 (Param: the schema's entries, for its readers)

# The scene families are registered objects (geometry/family.py, one module each): each owns its geometry
# keys, its regimes' defaults of them, its default mesh size and its equipment.
FAMILIES = tuple(geometry.FAMILIES)
TUMBLERS = tuple(n for n, f in geometry.FAMILIES.items() if f.equipment == "tumbler")
SILOS = tuple(n for n, f in geometry.FAMILIES.items() if f.equipment == "silo")
REGIMES = ("funnel", "mass")
PERCOLATION_LAWS = ("thesis_linear", "thesis_K_of_omega", "thesis_power", "cage_theory", "bridgwater",
                    "schlick_2015", "trewhela_2021")
CONCENTRATION_FACTORS = ("one_minus_omega", "critical_fraction")
OUTLET_MODES = tuple(outlet_modes.MODES)          # registered objects (outlet_modes/), one module each
SAMPLES_MODES = ("fixed_volume", "equal_mass")
FINES_STABILISATIONS = ("streamline_diffusion", "supg")
FINES_INTERFACE_TRANSPORTS = ("volume", "fraction")
# The PETSc objects a run builds: an option for anything else would be silently ignored (case.py refuses it).
PETSC_OPTION_PREFIXES = ("snes_", "ksp_", "pc_", "mat_", "fieldsplit_", "sub_")
# The rheology laws are registered objects (rheology_laws/): each owns its keys of physics.rheology, the
# defaults it derives and the blocks it needs; the RHEOLOGY table holds the keys they share.
RHEOLOGY_LAWS = tuple(rheology_laws.LAWS)
FIELD_NAMES = ("u", "u_lab", "p", "theta", "fluidity", "phi", "eta", "shear_rate", "inertial_number", "omega",
               "fines", "mean_diameter")


# --------------------------------------------------------------------------------------------------
# Scene geometry: each family's table of scene.geometry, and the defaults that depend on the regime (they
# override the family table), from the families (geometry/); docs/scenes.md
# --------------------------------------------------------------------------------------------------
GEOMETRY: Dict[str, Dict[str, Param]] = {name: f.params for name, f in geometry.FAMILIES.items()}
REGIME_DEFAULTS: Dict[str, Dict[str, Dict[str, Any]]] = {name: f.regime_defaults
                                                         for name, f in geometry.FAMILIES.items() if f.regime_defaults}
# Default element sizes per family (m): the finest that keeps a default run at minutes on 2 cores.
MESH_SIZE_DEFAULTS = {name: f.mesh_size for name, f in geometry.FAMILIES.items() if f.mesh_size is not None}

MESH: Dict[str, Param] = {
    "size": F(None, "m", "element size in the bulk; null = family default "
              + ", ".join(f"{k} {v:g}" for k, v in MESH_SIZE_DEFAULTS.items()) + " (gmsh: required)", gt=0,
              optional=True),
    "wall_size": F(None, "m", "element size at walls; null = no wall refinement", gt=0, optional=True),
    "outlet_size": F(None, "m", "element size at the outlet; null = no outlet refinement", gt=0,
                     optional=True),
    "surface_size": F(None, "m", "element size at the initial free surface; null = no refinement",
                      gt=0, optional=True),
    "transition": F(0.02, "m", "distance over which a refined size grows back to `size`", gt=0),
    "max_cells": I(300000, "-", "refuse a mesh estimated (from the sizes, before meshing) to have more cells", gt=0,
                   source="assumption: ~1 GB and hours per simulated second on 2 cores; at least 200 are needed"),
}

SCENE: Dict[str, Any] = {
    "family": S(None, "scene family", choices=FAMILIES, required=True),
    "regime": S(None, "silo flow regime (selects the regime's geometry defaults); silos only",
                choices=REGIMES, optional=True),
    "axisymmetric": B(False, "silos only: solve the r-z half-section (r >= 0, weight 2 pi r)"),
    "geometry": "GEOMETRY",   # family-dependent table above
    "mesh": MESH,
}

MATERIAL: Dict[str, Param] = {
    "density": F(1500.0, "kg/m^3", "bulk density of the granular material rho_g", gt=0,
                 source="thesis table 3.2"),
    "diameter": F(0.9e-3, "m", "particle diameter d used by the rheology when no mixture is modelled",
                  gt=0, source="thesis table 3.2"),
    "fine_diameter": F(None, "m", "fine particle diameter d_f (segregation)", gt=0, optional=True),
    "coarse_diameter": F(None, "m", "coarse particle diameter d_c (segregation)", gt=0, optional=True),
    "solid_fraction": F(0.6, "-", "solid volume fraction nu of the bed: particle density rho_g/nu (Poole's "
                        "random-mixture variance needs particle masses)", gt=0, le=1,
                        source="assumption: random packing of spheres"),
    "mixture_diameter": B(False, "rheology uses the local <d> = omega d_f + (1-omega) d_c"),
    "friction": F(0.5, "-", "effective friction coefficient mu = tan(internal friction angle)", gt=0,
                  source="thesis table 3.1"),
    "theta_star": F(12.0, "m^2/s^2", "granular temperature scale theta*", gt=0,
                    source="thesis table 3.1"),
    "eta0": F(4.0, "1/s", "viscosity pre-factor eta_0 (R1)", gt=0,
              source="thesis table 3.1 (tumblers); 0.2 for silos, section 5.3"),
    "k0": F(4.0, "1/s", "fluctuation-energy conductivity pre-factor k0, k' = k0 rho_g d^2", ge=0,
            source="thesis table 3.1"),
    "slip_ratio": F(4.0, "-", "Navier slip length over particle diameter lambda/d", gt=0,
                    source="thesis table 3.1 (300 for the Ding validation drum)"),
    "side_wall_friction": F(None, "-", "planar cases: macroscopic friction coefficient mu_w (wall shear over "
                            "normal stress of the sliding grains) of the front and back walls of a quasi-2D cell "
                            "of depth operation.planar_depth W, the body force -mu_w p (2/W) u/|u| (Jop, "
                            "Forterre & Pouliquen 2005); null = no side walls. Not a DEM's grain-wall contact "
                            "coefficient: the flow carries less (docs/model.md, M2w)", ge=0,
                            optional=True, source="Jop, Forterre & Pouliquen (2005)"),
    "side_wall_slip_speed": F(1e-3, "m/s", "u_s of the regularised direction u/sqrt(|u|^2 + u_s^2) of the side-wall "
                              "friction: below u_s it acts as a drag mu_w p (2/W)/u_s", gt=0,
                              source="assumption: small against the flows of interest (cm/s to m/s)"),
    "air_density": F(1.2, "kg/m^3", "air density rho_a", gt=0),
    "air_viscosity": F(1.8e-5, "Pa s", "air viscosity eta_a (raise for conditioning; report it)", gt=0),
    "air_bulk_viscosity": F(1.8e-5, "Pa s", "closed tumblers: air gets p = -zeta_a div u so its pressure "
                            "stays at the gauge zero (fixes the pressure level without a fixed air point)",
                            gt=0, source="assumption: equal to the air viscosity"),
    "air_relief_fraction": F(0.05, "-", "the pressure relief acts only where phi < this (pure air): a "
                             "granular film at a wall keeps its pressure and carries the bed's weight",
                             gt=0, le=0.5, source="assumption: a relieved film lubricated the bed (measured)"),
}

RHEOLOGY: Dict[str, Param] = {
    "law": S("artoni_theta", "granular rheology: " + "; ".join(f"{name}, {law.description}"
                                                           for name, law in rheology_laws.LAWS.items()),
             choices=RHEOLOGY_LAWS,
             source="; ".join(f"{law.source} ({name})" for name, law in rheology_laws.LAWS.items())),
    "mu_s": F(0.38, "-", "the yield friction mu_s = tan(20.9 deg) of the friction laws (mu(I) and the laws built on its constants)", gt=0,
              source="Jop, Forterre & Pouliquen (2006), glass beads d = 0.5 mm"),
    "mu_2": F(0.64, "-", "the limiting friction mu_2 = tan(32.76 deg) of mu(I) at large I", gt=0,
              source="Jop, Forterre & Pouliquen (2006), glass beads"),
    "I_0": F(0.279, "-", "the inertial number scale I_0 of mu(I)", gt=0,
             source="Jop, Forterre & Pouliquen (2006), glass beads"),
    "interface_pressure_band": F(None, "-", "the laws of the pressure (not artoni_theta): where the diffuse interface's band b eps_phi "
                                 "(b this) is thicker than a grain, the pressure floor p_s in it grows to the band's "
                                 "weight, by rho_g |g| (b eps_phi - d) (1 - phi_s(phi)): the mesh does not resolve "
                                 "the band's pressure; 0 = the grain layer's floor everywhere; null = 2 in tumblers, "
                                 "in silos the law's (" + ", ".join(f"{n} {law.silo_interface_band:g}" for n, law in
                                                                  rheology_laws.LAWS.items() if law.pressure_band) + ")", ge=0, optional=True,
                                 source="measured: 0 and 1 ran away in the thesis drum, 2 held; silos with mu_I 0 "
                                        "(docs/calibration.md#physics-rheology-interface-pressure-band)"),
    "eta_max": F(None, "Pa s", "smooth cap of eta_g (static material creeps at ~mu p/eta_max); null = the law's "
                 "default (" + ", ".join(f"{n} {law.defaults['eta_max']:g}" for n, law in rheology_laws.LAWS.items()) + ")", gt=0, optional=True,
                 source="assumption (model.md): measure its effect; mu_I at 1e5 (3 mm DEM drum): Newton stalled "
                        "at its round-off floor and dt fell to 5e-5 s by t = 0.06 s; at 1e4 dt_max, 1 iteration"),
    "eta_min": F(None, "Pa s", "smooth lower bound of eta_g: unconfined granular films at walls cannot turn "
                 "water-like and run away; null = the law's default (" + ", ".join(
                     f"{n} {law.defaults['eta_min']:g}" for n, law in rheology_laws.LAWS.items()) + "; mu_I's "
                 "flowing layers are at 0.2-2 Pa s)", ge=0, optional=True,
                 source="assumption: an order below the flowing zones' viscosity; mu_I, 4 mm DEM drum to 3 s: with 0 "
                        "and 0.01 a film at the upper contact line ran away (14 m/s) at 2.28 / 2.57 s, with 0.03 it "
                        "completed (611 steps, 25 rejected)"),
    "shear_rate_floor": F(1.0e-3, "1/s", "gamma_dot_0 in |gamma_dot| = sqrt(2D:D + gamma_dot_0^2)", gt=0,
                          source="model.md default"),
    "theta_min": F(0.05, "m^2/s^2", "lower bound kept on theta", gt=0,
                   source="assumption: exp(theta*/theta_min) far beyond eta_max"),
    "pressure_floor": F(None, "Pa", "p_s of the smooth positive part p+ = (p + sqrt(p^2 + p_s^2))/2, the "
                        "least confining pressure of the dissipation; null = rho_g |g| d (one grain layer)",
                        gt=0, optional=True,
                        source="assumption: without it theta runs away where p -> 0 at the free surface"),
    "theta_upwind_factor": F(0.5, "-", "streamline-upwind diffusion c xi(Pe) (3/2) rho h u u/|u| of the theta transport "
                             "(T1); 0 = plain Galerkin, which let theta undershoot to -5 in air pockets at "
                             "1.2 rad/s", ge=0,
                             source="assumption: the segregation block's factor (benchmarks/segregation_shocks)"),
    "theta_initial": F(1.2, "m^2/s^2", "initial granular temperature theta_0", gt=0,
                       source="assumption: the flowing theta of model.md (a cold bed did not yield, measured) "
                              "(docs/calibration.md#physics-rheology-theta-initial)"),
    "theta_inertia": F(1.0, "-", "c_theta of T1c: multiplies the theta storage and transport c_theta (3/2) rho "
                       "(d theta/dt + u.grad theta), i.e. the theta relaxation time; 1 = model.md's T1", gt=0,
                       source="model.md (T1); the tumbler cases use 0.1, measured: docs/model.md (T1c)"),
    # the laws' own keys (rheology_laws/)
    **{key: param for law in rheology_laws.LAWS.values() for key, param in law.params.items()},
}

PERCOLATION: Dict[str, Param] = {
    "law": S("thesis_K_of_omega", "percolation velocity law", choices=PERCOLATION_LAWS),
    "K": F(2.0, "-", "constant K of thesis_linear / thesis_power", ge=0,
           source="assumption: order of the thesis fig. 5.7 optimal K"),
    "K_T": F(-2.4, "-", "intrinsic part of K(omega) = K_S (1-omega) + K_T", source="thesis eq. 5.1 fit"),
    "K_S": F(7.9, "-", "concentration part of K(omega)", source="thesis eq. 5.1 fit"),
    "exponent": F(1.5, "-", "shear-rate exponent n of thesis_power", gt=0, source="thesis 5.5.3"),
    "A": F(0.7, "-", "cage-theory pre-factor A", ge=0, source="thesis eq. 6.25"),
    "k": F(1.2, "-", "cage-theory k", gt=0, source="thesis eq. 6.25"),
    "m": F(3.0, "-", "cage-theory m", gt=0, source="thesis eq. 6.25"),
    "void_fraction": F(0.4, "-", "cage-theory void fraction epsilon", gt=0, lt=1,
                       source="thesis eq. 6.25"),
    "A_b": F(-8.0, "-", "Bridgwater exponent A_b", source="thesis eq. 6.4"),
    "C_S": F(0.26, "-", "schlick_2015: C_S of S = C_S d_f ln(d_c/d_f) in v_s = S |gamma_dot| (1 - omega)", ge=0,
             source="Schlick et al. 2015 (J. Fluid Mech. 765), DEM of bounded heaps; form of Fan et al. 2014"),
    "B": F(0.3744, "-", "trewhela_2021: B of q = F(R, omega) B rho_s g |gamma_dot| d^2 / (C rho_s g d + p)", ge=0,
           source="Trewhela, Ancey & Gray 2021 (J. Fluid Mech. 916 A55), fitted to intruders in an immersed, "
                  "refractive-index-matched shear cell; dry grains here take rho_s, the particle density"),
    "C": F(0.2712, "-", "trewhela_2021: C of the pressure scale C rho_s g d below which q stops growing as p "
           "falls", gt=0, source="Trewhela, Ancey & Gray 2021 (J. Fluid Mech. 916 A55)"),
    "E": F(2.0957, "-", "trewhela_2021: E of the asymmetry F = (R - 1) + E (1 - omega) (R - 1)^2, R = d_c/d_f",
           ge=0, source="Trewhela, Ancey & Gray 2021 (J. Fluid Mech. 916 A55)"),
    "concentration": S("one_minus_omega", "concentration factor f(omega)",
                       choices=CONCENTRATION_FACTORS),
}

SEGREGATION: Dict[str, Param] = {
    "omega0": F(0.2, "-", "initial uniform fines mass fraction", ge=0, le=1),
    "diffusivity": F(0.0, "m^2/s", "isotropic diffusion D_omega (thesis: no physical meaning; measured)", ge=0),
    "shear_diffusion": F(0.0, "-", "C_D of the physical, shear-driven diffusion C_D |gamma_dot| d^2 (d the local "
                         "mean diameter) added to D_omega; 0 = none (the thesis's model). Fan et al. 2014 "
                         "measured 0.042 in DEM of bounded heaps", ge=0,
                         source="Fan et al. 2014 (J. Fluid Mech. 741): D = 0.042 gamma_dot d^2"),
    "upwind_factor": F(0.5, "-", "streamline-upwind diffusion c h (u u/|u| + v_s g g) along the transport "
                       "directions (0 = plain Galerkin, unstable at high cell Peclet numbers)", ge=0,
                       source="benchmarks/segregation_shocks.py: the smallest bounded error per second "
                              "(docs/calibration.md#physics-segregation-params-upwind-factor)"),
    "stabilisation": S("streamline_diffusion", "the fines transport's stabilisation: streamline_diffusion adds "
                       "upwind_factor h (u u/|u| + v_s g g) to D (O(h), also where the solution is smooth); supg "
                       "is consistent (Brooks & Hughes 1982): the residual of S1 tested by tau a.grad(s), "
                       "a = u + v_s g_hat, tau = ((2/dt)^2 + (2|a|/h)^2 + (4D/h^2)^2)^(-1/2) (Shakib, Hughes & "
                       "Johan 1991), zero where the equation is satisfied (upwind_factor then unused)",
                       choices=FINES_STABILISATIONS, source="streamline_diffusion: the thesis cases' "
                       "calibrations were made with it"),
    "interface_transport": S("volume", "how the fines ride on the level set's own operators (L1's "
                             "reinitialisation flux F, L1e's escape flux J_e): volume gives c the operator "
                             "F(c), linear in c but a diffusion gamma_r eps of omega throughout the bed (at "
                             "phi = 1, F(c) = -gamma_r eps grad c); fraction carries the fines at their own "
                             "fraction, omega F(phi), with F(c)'s diffusion of omega kept only in the interface's band "
                             "(docs/model.md, S1i); J_e is carried "
                             "as omega J_e in both", choices=FINES_INTERFACE_TRANSPORTS,
                             source="volume: every segregation result in docs/ was made with it; with supg "
                                    "and only a physical diffusion it is what keeps the DEM silo bounded "
                                    "(docs/validation.md)"),
    "shock_capturing": F(0.0, "-", "stabilisation supg: c_dc of the discontinuity-capturing diffusion "
                         "c_dc (h/2) |R| / |grad c| (Tezduyar's YZbeta, beta = 1), R the strong residual of "
                         "S1: zero where S1 holds, where it does not (a front sharper than the mesh) the "
                         "diffusion that bounds it (docs/model.md, S1dc); 0 = none", ge=0,
                         source="Tezduyar (2004); Bazilevs, Calo, Tezduyar & Hughes (2007)"),
    "crosswind_factor": F(0.1, "-", "crosswind diffusion c_cw h |u| (I - u u/|u|^2) of the fines (0 = none)",
                          ge=0, source="measured: without it omega undershot to -0.05 at a funnel outlet "
                                       "(docs/calibration.md#physics-segregation-params-crosswind-factor)"),
    "phase_floor": F(0.05, "-", "omega = c/sqrt(phi^2 + floor^2), clamped to [0, 1], from the fines volume "
                     "fraction c (0.1 % low where granular)", gt=0,
                     source="assumption: 1e-3 let noise in the air's c blow up (measured)"),
    "percolation": PERCOLATION,
}

INTERFACE: Dict[str, Param] = {
    "thickness": F(None, "m", "eps_phi; null = half the bulk element size", gt=0, optional=True),
    "reinit_speed": F(None, "m/s", "gamma_r; null = the scene velocity scale (tumblers 2|omega|R, silos "
                      "the mean discharge velocity in the cylinder), at least reinit_speed_min; a tumbler at rest "
                      "sqrt(g d), a grain's fall over its own size", gt=0, optional=True),
    "reinit_speed_min": F(2.5e-3, "m/s", "the least default gamma_r (reinit_speed null): a slow scene's own speed "
                          "keeps no profile against the spurious currents at its surface", gt=0,
                          source="measured (docs/model.md, L1): a mass-flow silo at outlet_rate 1e-7 (its own speed "
                                 "1.3e-5 m/s) failed at 0.83 s, and ran 10 s with 2.5e-3 m/s (1e-3 failed); below "
                                 "every shipped case's own speed (the funnel silo's 2.8e-3)"),
    "normal_regularisation": F(1e-3, "-", "delta in n = grad phi / sqrt(|grad phi|^2 + (delta/eps)^2)", gt=0),
    "escape_speed": F(None, "m/s", "v_e of the air escape flux (L1e): where grains and air are mixed more "
                      "than a resolved interface explains, grains drift along g at v_e (air rises out); "
                      "null = sqrt(g d), a grain's fall over its own size; 0 switches it off",
                      ge=0, optional=True),
}

PHYSICS: Dict[str, Any] = {
    "flow": B(True, "mass + momentum (M1, M2)"),
    "temperature": Param("bool", None, "-", "granular temperature (T1); null = as the rheology law needs "
                         "(artoni_theta yes, others no)", optional=True),
    "fluidity": Param("bool", None, "-", "granular fluidity g (F1); null = as the rheology law needs "
                      "(nonlocal_fluidity yes, others no)", optional=True),
    "interface": B(True, "level set phi (L1); off means the domain is all granular"),
    "segregation": B(False, "fines fraction omega (S1, S2)"),
    "gravity": F(9.81, "m/s^2", "|g|", gt=0),
    "coriolis": B(False, "tumblers: add -2 rho Omega x u"),
    "centrifugal": B(False, "tumblers: add -rho Omega x (Omega x x)"),
    "rheology": RHEOLOGY,
    "interface_params": INTERFACE,
    "segregation_params": SEGREGATION,
}

OPERATION: Dict[str, Param] = {
    "rotation_speed": F(0.3, "rad/s", "tumblers: rotation speed omega (sign sets the sense)",
                        source="thesis table 3.2"),
    "frame": S("tumbler", "tumblers: the frame the equations are solved in: tumbler (the walls at rest, gravity "
               "turning, thesis eqs. 3.8-3.9) or lab (gravity fixed, the wall moving at Omega x x, the rolling bed's "
               "surface steady on the mesh; a circular drum only, scene.family drum)", choices=("tumbler", "lab"),
               source="benchmarks/drum_frames.py: 1.8x fewer Newton iterations a revolution, h/d 6.3 d lower "
                      "(docs/validation.md#speed)"),
    "outlet_mode": S("rate", "silos: " + "; ".join(f"{name}, {mode.description}"
                                                   for name, mode in outlet_modes.MODES.items()),
                     choices=OUTLET_MODES),
    "outlet_rate": F(None, "m^3/s", "silos: imposed volumetric rate; null = regime default "
                     "(2.2e-5 funnel, 1.5e-4 mass, thesis 5.2)", gt=0, optional=True),
    "planar_depth": F(None, "m", "planar cases: the cell depth W that volumes, rates and masses are per and "
                      "that side-wall friction acts across; required for planar silos and with side-wall friction",
                      gt=0, optional=True),
    "beverloo_C": F(0.58, "-", "Beverloo coefficient C", gt=0, source="Nedderman (2005)"),
    "beverloo_k": F(1.5, "-", "Beverloo empty-annulus coefficient k", ge=0, source="Nedderman (2005)"),
    "outlet_profile_exponent": F(8.0, "-", "silos: outlet velocity U0 (1 - (r/a)^k), the plug flow of model.md "
                                 "smoothed to zero at the outlet edge, normalised to the discharge rate; a "
                                 "pure plug's jump at the outlet-wall corner piled phi up to 1.9 there", gt=0,
                                 source="assumption: measured with k = infinity (plug)"),
    "outlet_ramp": F(0.5, "s", "silos: the outlet speed rises linearly to its value over this time", ge=0,
                     source="measured: 0.05 s stalled the default funnel silo's start "
                            "(docs/calibration.md#operation-outlet-ramp)"),
    "stages": Param("list", ["discharge"], "-", "silos: the run's stages, in this order: fill (the silo starts "
                    "empty; grains are fed at fill_rate onto the heap under the feed point, the outlet closed, until "
                    "the fed volume equals the bed below scene.geometry.fill_level), rest (rest_time with the "
                    "outlet closed and no feed), discharge (the outlet open); without fill the silo starts filled "
                    "and well mixed", choices=("fill", "rest", "discharge")),
    "fill_rate": F(None, "m^3/s", "fill stage: granular (bulk) volume fed per second (planar: for the "
                   "planar_depth)", gt=0, optional=True),
    "fill_width": F(None, "m", "fill stage: width (planar) or diameter (axisymmetric, on the axis) of the feed, "
                    "a source of grains that sits on the heap under the feed point (the stream's fall through "
                    "the air is not modelled)", gt=0, optional=True),
    "fill_centre": F(0.0, "m", "fill stage, planar silos: x of the feed point (0 = above the outlet's centre)"),
    "fill_omega": F(None, "-", "fill stage: fines fraction of the feed; null = physics.segregation_params.omega0",
                    ge=0, le=1, optional=True),
    "rest_time": F(1.0, "s", "rest stage: its duration (the heap comes to rest before the outlet opens)", gt=0),
    "stop_fraction": F(0.95, "-", "silos: stop at this fraction of the mass inside when the outlet opens "
                       "discharged", gt=0,
                       le=1),
    "stop_when_sampled": B(False, "silos: stop once the output.samples fixed_volume samples are complete (they are "
                           "those the whole discharge gives; what would flow after them is not simulated, so the "
                           "fraction discharged and the final state are the stop's). equal_mass samples cut all "
                           "that is discharged and a run without fines has none: they wait for the other stops",
                           source="docs/calibration.md#operation-stop-when-sampled"),
    "stall_fraction": F(0.02, "-", "silos: stop when, after the ramp, the granular outflow falls below this "
                        "fraction of the discharge rate (the imposed outlet then draws only air)", ge=0, lt=1,
                        source="measured: the default funnel silo's outflow ends near 90 % discharged "
                               "(docs/calibration.md#operation-stall-fraction)"),
    "stall_window": F(1.0, "s", "silos: the stall test takes the granular outflow averaged over this last time "
                      "(the volume discharged over it, divided by it); 0 = the last step's own outflow", ge=0,
                      source="measured: single steps' outflow dipped to 2 % where air passed the outlet while it "
                             "flowed on at ~8 % (docs/calibration.md#operation-stall-window)"),
}

TIME: Dict[str, Param] = {
    "end_time": F(60.0, "s", "simulated end time", gt=0, source="thesis 3.2 (60 s tumbler runs)"),
    "dt_initial": F(1.0e-3, "s", "first time step", gt=0),
    "dt_min": F(1.0e-6, "s", "smallest step before the run stops as failed", gt=0),
    "dt_max": F(0.05, "s", "largest step (a step is also never longer than output.interval, so that every "
                "interval has its field output)", gt=0),
    "cfl": F(None, "-", "optional bound on max|u| dt / h", gt=0, optional=True),
    "growth": F(1.25, "-", "dt growth factor after an easy step", gt=1),
    "cut": F(0.5, "-", "dt factor after a failed step", gt=0, lt=1),
    "target_iterations": I(4, "-", "Newton iterations per step the controller aims at", gt=0),
    "error_tolerance": F(None, "-", "local error per step: the step is sized so that the BDF2 truncation "
                         "error estimate (2/11 of the distance between the solution and the quadratic "
                         "extrapolation of the last three states; the largest over the fields of its RMS "
                         "divided by the field's scale) stays below this, and rejected above it; Newton's "
                         "iteration count can still cut the step but no longer grows it; null = iteration "
                         "count control only", gt=0, optional=True),
}

OUTPUT: Dict[str, Any] = {
    "directory": S(None, "run directory; null = runs/<case name>", optional=True),
    "interval": F(0.5, "s", "simulated time between field outputs (written at the first step at or past each "
                  "output time; it also bounds the step, time.dt_max)", gt=0),
    "fields": Param("list", None, "-", "fields written to fields.xdmf; null = all the active blocks "
                    "produce", choices=FIELD_NAMES, optional=True),
    "checkpoint_steps": I(50, "-", "checkpoint every N accepted steps", gt=0),
    "checkpoint_minutes": F(10.0, "min", "and at least every this many wall-clock minutes", gt=0),
    "samples_mode": S("fixed_volume", "silos: how the discharged stream is cut into samples: fixed_volume "
                      "(consecutive samples of sample_volume, x = fraction of the fill) or equal_mass (all that "
                      "was discharged in `samples` equal parts, x = fraction of the total discharged, as "
                      "ASTM D6940 and the DEM reference cut them)", choices=SAMPLES_MODES, source="thesis 5.4.1"),
    "samples": I(18, "-", "silos: number of outlet samples (fixed_volume: at most this many)", gt=0,
                 source="thesis 5.4.1"),
    "sample_volume": F(55e-6, "m^3", "silos, fixed_volume mode: volume of one outlet sample", gt=0,
                       source="thesis 5.4.1"),
    "data": S(None, "CSV of measured points to overlay and compare with ('#' header naming the source): silos "
              "fraction_discharged, normalized_fines_fraction; tumblers fraction, depth, u_parallel (a lab-frame "
              "profile along the surface normal at that chord fraction)", optional=True),
    "profile_fractions": Param("floats", [0.2, 0.5, 0.8], "-", "tumblers: chord fractions of the reported "
                               "velocity profiles and active depths", gt=0, lt=1, source="thesis table 3.3"),
}

SOLVER: Dict[str, Any] = {
    "quadrature_degree": I(4, "-", "quadrature degree of the nonlinear forms", gt=0,
                           source="docs/solver-notes.md: automatic degree was 3.2x slower"),
    "coupling": S("split", "monolithic: one SNES for all active blocks; split: the flow blocks, then "
                  "the segregation block (c lagged in the flow step), each with its own SNES",
                  choices=("monolithic", "split"),
                  source="benchmarks/segregation_coupling.py: split faster at the same outlet curve "
                         "(docs/calibration.md#solver-coupling)"),
    "flow_element": S("taylor_hood", "the flow's element: taylor_hood (P2 velocity, P1 pressure: inf-sup stable) or "
                      "equal_order (P1 velocity and pressure, stabilised by the pressure gradient's part off its P1 "
                      "projection, M1s: fewer dofs and a sparser LU, at a first-order error in the velocity's gradient; "
                      "its start-ups failed with a fill stage and with mu_I's funnel silo, and the funnel silo on a "
                      "1.33x finer mesh at 26.7 s; cases/drum.yaml and sdc.yaml use it)",
                      choices=("taylor_hood", "equal_order"),
                      source="benchmarks/speed.py --full: the drum's revolution 2.5x cheaper at h/d +0.7 d, the funnel "
                             "silo's discharge 2.5x cheaper at its samples 1.7 % off (docs/calibration.md#solver-flow-element)"),
    "pspg_scale": F(1.0, "-", "equal_order: alpha of the stabilisation's parameter tau = alpha [(2 rho_g/dt)^2 + "
                    "(2 rho_g |u|/h)^2 + (4 eta/h^2)^2]^(-1/2) (M1s), eta and u of the last accepted step", gt=0,
                    source="Tezduyar (1992), Adv. Appl. Mech. 28, 1-44: the parameter with alpha = 1; 0.3 put the funnel "
                           "silo's first 10 s within 0.47 % of Taylor-Hood's, 1 within 0.75 % (docs/calibration.md#solver-flow-element)"),
    "nitsche_penalty": F(1000.0, "-", "beta of the Nitsche term beta eta/h (u.n)(v.n) on walls", gt=0,
                         source="measured: 20 let a silo's wall leak where the outlet flow turns "
                                "(docs/calibration.md#solver-nitsche-penalty)"),
    "nitsche_viscosity": S(None, "the viscosity eta of the walls' Nitsche penalty beta eta/h (u.n)(v.n): granular "
                           "(eta_g, also where air touches the wall), or mixture (the mixture's, P2: the air's where "
                           "air touches the wall); null = the law's (" + ", ".join(
                               f"{n} {law.nitsche_viscosity}" for n, law in rheology_laws.LAWS.items()) + ")",
                           choices=("granular", "mixture"), optional=True,
                           source="measured: on the mixture's the funnel silo's wall leaked 1.9 % of the discharge "
                                  "through its air and two silo runs failed; mu_I's eta_g in air is its cap, which "
                                  "stalled its start-ups (docs/calibration.md#solver-nitsche-viscosity)"),
    "max_speed": F(None, "m/s", "a step whose max |u| exceeds this is rejected as non-physical; null = "
                   "20 sqrt(|g| L), L the scene size", gt=0, optional=True),
    "max_acceleration": F(2e4, "m/s^2", "a step whose largest speed rises faster than this (the first step from "
                          "rest or after a stage's restart excepted) is rejected as a runaway (a huge value "
                          "turns the test off)", gt=0,
                          source="measured: accepted steps of the stored benchmark runs rose at most 820 m/s^2; a "
                                 "runaway at 4.7e4 m/s^2 (docs/calibration.md#solver-max-acceleration)"),
    "theta_floor": F(-0.5, "m^2/s^2", "a step whose theta falls below this where granular is rejected: the "
                     "cold static bed drifts slightly below 0 (harmless: eta is at its cap below theta_min), a "
                     "broken state runs to -1e5", lt=0, source="assumption: measured drift -0.05 at 1.2 rad/s"),
    "fraction_tolerance": F(0.05, "-", "a step whose omega leaves [-tol, 1 + tol] in the bed (phi >= 0.9) is "
                            "rejected", gt=0),
    "fines_volume_bound": F(0.5, "-", "a step whose fines volume fraction c = phi omega leaves [-bound, 1 + bound] "
                            "anywhere is rejected (a blow-up); the interface's small undershoots are reported", gt=0,
                            source="assumption: an interface at the outlet undershot c to -0.05 (measured) "
                                   "(docs/calibration.md#solver-fines-volume-bound)"),
    "predictor": B(True, "start Newton from the linear extrapolation of the last two steps"),
    "min_iterations": I(1, "-", "Newton iterations every step takes even when the predictor already meets "
                        "atol", ge=0,
                        source="measured: with 0 a silo's balances closed to 6e-4 only, with 1 to 1e-7 "
                               "(docs/calibration.md#solver-min-iterations)"),
    "viscosity_derivative": F(1.0, "-", "the laws of the pressure (not artoni_theta): the fraction alpha of the granular viscosity's "
                              "derivative kept in Newton's Jacobian (1 = Newton; 0 = Picard for the viscosity, "
                              "eta D(du) only); the residual, hence the solution, is the same", ge=0, le=1,
                              source="measured: 1 best on the DEM silo; 0.9 helps the ADC and mu_I hoppers as a retry "
                                     "(docs/calibration.md#solver-viscosity-derivative)"),
    "air_relief_lagged": B(True, "closed tumblers: the air pressure relief (M1a) acts where the last accepted step's "
                           "phi is below material.air_relief_fraction, not the new phi's: the continuity rows are "
                           "then linear in the step's unknowns; false: decided by the new phi inside Newton",
                           source="benchmarks/speed.py --full: the drum's revolution in 3904 Newton iterations "
                                  "against 4720 (docs/validation.md#speed)"),
    "linear_solver": S("direct", "how each Newton system is solved: direct, one LU of the whole system (MUMPS); "
                       "fieldsplit, FGMRES with a block preconditioner over the fields (block_preconditioner.py: "
                       "a Schur factorisation of the flow block with ILU on the velocity and the 1/eta-weighted "
                       "pressure mass matrix, ILU on each scalar field, one Gauss-Seidel sweep)",
                       choices=["direct", "fieldsplit"],
                       source="direct: the measured default of every shipped case (docs/validation.md#speed); "
                              "fieldsplit: benchmarks/krylov.py"),
    "fieldsplit_rtol": F(1e-5, "-", "fieldsplit: FGMRES's tolerance on the residual, relative to its start (an "
                         "inexact Newton step)", gt=0, lt=1),
    "fieldsplit_max_iterations": I(200, "-", "fieldsplit: FGMRES iterations at most (one restart cycle); an "
                                   "unconverged solve's direction still goes to the line search", gt=0),
    "reuse_factorisation": B(False, "Newton-Krylov: each Newton system is solved by GMRES preconditioned with the "
                             "LU factorisation of the step's first iteration, kept over the step's iterations and "
                             "refactored when GMRES needed more than solver.refactor_iterations (false: a new LU "
                             "every Newton iteration)",
                             source="benchmarks/speed.py: with the factors kept across steps too, 7-12 % slower on "
                                    "the default silo's and Taylor-Hood drum's windows; on the equal-order drum "
                                    "faster (docs/calibration.md#the-drum-cases-solver)"),
    "refactor_iterations": I(3, "-", "reuse_factorisation: GMRES iterations beyond which the next Newton iteration "
                             "refactors", gt=0,
                             source="measured: the best of four pairs with krylov_rtol on the drum's first 2 s, none "
                                    "faster than a new LU each iteration (docs/validation.md#speed)"),
    "krylov_max_iterations": I(30, "-", "reuse_factorisation: GMRES iterations at most (one restart cycle); an "
                               "unconverged GMRES's direction still goes to the line search, and the next Newton "
                               "iteration refactors", gt=0),
    "krylov_rtol": F(1e-4, "-", "reuse_factorisation: GMRES's tolerance on the preconditioned residual, relative "
                     "to its start (an inexact Newton step)", gt=0, lt=1,
                     source="measured: the best of four pairs with refactor_iterations on the drum's first 2 s "
                            "(docs/validation.md#speed)"),
    "max_iterations": I(25, "-", "Newton iterations before a step counts as failed", gt=0),
    "divergence_tolerance": F(1.0e2, "-", "a step's Newton counts as diverged (and the step as failed) once its "
                              "residual exceeds this times its first one (or times atol's, if larger): PETSc's "
                              "divergence test, which the solver's convergence test replaces", gt=1,
                              source="measured: against PETSc's default 1e4 the funnel silo's whole discharge took 17 % "
                                     "fewer Newton iterations, its samples within 0.017 %; the drum's revolution and "
                                     "14 one-second start-ups (9 cases' own laws, 5 with mu_I) step for step the same; "
                                     "1e4 had cut 12 % against none (docs/validation.md#speed)"),
    "atol": F(1.0e-6, "-", "absolute tolerance on the RMS residual density, each block divided by its "
              "load scale (momentum rho_g |g|, temperature mu rho_g |g| U, transport U/L)", gt=0),
    "rtol": F(1.0e-6, "-", "tolerance on the residual relative to the step's first one (either criterion "
              "ends Newton)", gt=0,
              source="measured: at the silo outlet's start-up the round-off floor lies above atol; 1e-8 "
                     "never converged there"),
    "update_tolerance": F(1e-10, "-", "Newton has also converged when its update is below this for every field, "
                          "relative to the field's scale (u: sqrt(|g| L), p: rho_g |g| L, theta: theta*, phi and c: "
                          "1); at the round-off floor neither residual criterion can be met", gt=0,
                          source="measured: a silo outlet start-up stalled at dt_min with the state unchanged"),
    "petsc_options": Param("mapping", {}, "-", "PETSc options passed through (override the defaults), names "
                           "without the leading '-' starting with snes_, ksp_, pc_, mat_, fieldsplit_ or sub_; the case check "
                           "sets each on a throwaway SNES, so a value PETSc rejects is a case error (options read "
                           "only at the factorisation, mat_mumps_*, are checked by PETSc at the first solve)"),
}

ROOT: Dict[str, Any] = {
    "name": S(None, "case name, the run folder's (runs/<name>/): a plain file name; null = the file's stem",
              optional=True),
    "scene": SCENE,
    "material": MATERIAL,
    "physics": PHYSICS,
    "operation": OPERATION,
    "time": TIME,
    "output": OUTPUT,
    "solver": SOLVER,
}

DEFAULT_OUTLET_RATE = {"funnel": 2.2e-5, "mass": 1.5e-4}   # m^3/s, thesis 5.2


def geometry_table(family: str, regime: Optional[str]) -> Dict[str, Param]:
    """The geometry parameters of `family` with the regime's defaults applied."""
    table = dict(GEOMETRY[family])
    for key, value in REGIME_DEFAULTS.get(family, {}).get(regime or "funnel", {}).items():
        p = table[key]
        table[key] = Param(p.kind, value, p.unit, p.doc, p.source, p.gt, p.ge, p.lt, p.le, p.choices,
                           p.optional, p.required)
    return table


def param_at(key: str) -> Optional[Param]:
    """The Param of a dotted case key (scene.geometry.<key>: the first family that has it), None for a key
    that is not one (or a section)."""
    node: Any = ROOT
    for part in key.split("."):
        if node == "GEOMETRY":
            node = next((GEOMETRY[f][part] for f in FAMILIES if part in GEOMETRY[f]), None)
        elif isinstance(node, dict):
            node = node.get(part)
        else:
            return None
    return node if isinstance(node, Param) else None


def markdown_reference() -> str:
    """The case reference (docs/case-reference.md), generated from this schema."""
    lines = ["| key | type / allowed | default | unit | meaning | source |", "|---|---|---|---|---|---|"]

    def emit(prefix: str, table: Dict[str, Any]):
        for key, p in table.items():
            path = f"{prefix}{key}"
            if isinstance(p, dict):
                emit(path + ".", p)
            elif p == "GEOMETRY":
                for fam in FAMILIES:
                    regimes = list(REGIME_DEFAULTS.get(fam, {None: None}).keys())
                    for regime in regimes:
                        label = fam + (f", {regime}" if regime else "")
                        for gkey, gp in geometry_table(fam, regime).items():
                            lines.append(_row(f"{path}.{gkey} ({label})", gp))
            else:
                lines.append(_row(path, p))

    emit("", ROOT)
    return "\n".join(lines) + "\n"


def _row(path: str, p: Param) -> str:
    default = "required" if p.required else ("null" if p.default is None else repr(p.default))
    cells = [f"`{path}`", p.allowed(), default, p.unit, p.doc, p.source]
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"   # a | inside a cell ends it

