# The LIGGGHTS quasi-2D flat-bottomed silo of shared/reference/dem/silo_flat_bottom (README there), as
# faithfully as the schema allows: a planar section of the 5 mm thick cell, the nonlocal fluidity law with
# the literature's glass-bead constants, the friction of the front and back walls, and a free orifice whose
# rate the flow sets. The flow's parameters are not tuned to the DEM's answer; the segregation constant K is
# fitted to its outlet samples (below).
scene:
  family: silo
  regime: funnel
  axisymmetric: false      # DEM: a quasi-2D cell, x in [-50, 50] mm, 5 mm thick
  geometry:
    diameter: 0.1          # DEM: 100 mm between the side walls
    hopper_half_angle: 90  # DEM: flat bottom
    outlet_width: 0.012    # DEM: central slot |x| < 6 mm
    cylinder_height: 0.13  # assumption: the DEM's closed top is irrelevant; 30 mm of air above the bed
    fill_level: 0.0995     # DEM: settled bed top at z = 99.5 mm
  mesh:
    size: 0.003            # assumption: 1.5 coarse grains
    outlet_size: 0.001     # assumption: resolves the arch over the 12 mm slot
    transition: 0.02       # assumption
material:
  density: 1413.0          # DEM: settled bulk density (solid fraction 0.565 of 2500 kg/m^3)
  solid_fraction: 0.565    # DEM
  diameter: 1.8e-3         # DEM: mass-mean diameter of 20 wt % 1 mm in 2 mm
  fine_diameter: 1.0e-3    # DEM
  coarse_diameter: 2.0e-3  # DEM
  mixture_diameter: true   # the rheology's I uses the local mean diameter
  slip_ratio: 0.5          # DEM walls are frictional (0.4): a rough wall, slip within half a grain
  side_wall_friction: 0.4  # DEM: particle-wall friction of the front and back walls
  air_viscosity: 1.0e-3    # as the thesis silo cases: conditioning (an air jet ran away at 1.8e-5)
physics:
  rheology:
    law: nonlocal_fluidity # mu_s, mu_2, I_0, A: the schema's glass-bead values (Jop et al. 2006, Henann &
                           # Kamrin 2013). benchmarks/dem_validation.py: rate 14.8 g/s against the DEM's 13.6,
                           # 3 rejected of 303 steps; mu_I gave 25.2 g/s and rejected 268 of 3559 steps
  segregation: true
  segregation_params:
    omega0: 0.2            # DEM: 20.00 wt % fines (its weak filling-induced sorting is not modelled)
    percolation:
      law: thesis_linear   # thesis eq. 2.12, v_s = K d_c (1 - omega)(1 - d_f/d_c) |gamma_dot|
      K: 1.25              # fitted on this DEM silo's 18 outlet samples (benchmarks/dem_silo_segregation.py,
                           # results/dem_silo_segregation.csv), the best of the closures it fitted; the
                           # thesis's K(omega), fitted to other materials, is the schema's default
operation:
  outlet_mode: free        # DEM: the slot opens to the atmosphere at t = 0.40 s
  planar_depth: 0.005      # DEM: 5 mm between the front and back walls
  stop_fraction: 1.0       # the flow ends the discharge (dead zones), not a fraction
time:
  end_time: 12.0           # DEM: the last grain left 11.6 s after opening
  dt_max: 0.1              # measured: against 0.01 s, 816 Newton iterations instead of 1758, the samples within
                           # NRMSE 0.30 %, the rate +0.6 % (benchmarks/speed.py --full --scenes dem_silo)
  dt_initial: 2.5e-4       # measured: the first step, at the schema's 1e-3 s and then 5e-4 s, failed after 25 Newton
                           # iterations each and passed at 2.5e-4 s: the same run, 50 iterations fewer
  target_iterations: 6     # measured: the step grows after 3 Newton iterations too: 198 steps instead of 303,
                           # 65 s instead of 90 s, the samples within NRMSE 0.41 %, the rate -0.4 % (the same)
output:
  interval: 0.1
  samples_mode: equal_mass # DEM: 18 equal-mass samples of all that was discharged
  samples: 18
