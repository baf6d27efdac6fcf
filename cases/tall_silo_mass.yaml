# Tall silo in mass flow, chapter 5 (after Arteaga & Tuzun 1990): acrylic granules and radish seeds.
scene:
  family: tall_silo
  regime: mass
  axisymmetric: true           # assumption: the silo is a body of revolution (thesis ran planar 2D)
  geometry:
    diameter: 0.15             # assumption (scenes.md): figure 5.2 dimensions lost
    cylinder_height: 0.6       # assumption (scenes.md)
    hopper_half_angle: 15.0       # assumption (scenes.md): null = flat bottom (funnel), 15 deg (mass)
    outlet_width: 0.03           # assumption (scenes.md)
    fill_level: 0.724             # assumption: 0.5 m of material in the cylinder, air above
  mesh:
    size: 0.008                # assumption: default resolution
    outlet_size: 0.003         # assumption
    transition: 0.05           # assumption
material:
  air_viscosity: 1.0e-3        # assumption: the end of a discharge drove air at 1.8e-5 Pa s to 20 m/s (measured);
                               # 1e-3 moved the funnel outlet curve by NRMSE 0.03 %
  density: 600.0               # thesis table 5.1
  diameter: 1.0e-3             # assumption: replaced by the local mixture diameter
  fine_diameter: 0.605e-3      # thesis table 5.1
  coarse_diameter: 2.41e-3     # thesis table 5.1 (d_c/d_f = 4)
  mixture_diameter: true       # thesis 5.3
  eta0: 0.2                    # thesis 5.3
physics:
  segregation: true
  segregation_params:
    omega0: 0.2                # thesis 5.4.2
    percolation:
      law: thesis_power        # thesis 5.5.3: |gamma_dot|^(3/2) in tall silos
      exponent: 1.5            # thesis 5.5.3
operation:
  outlet_mode: beverloo        # scenes.md: outlet rate from Beverloo unless given
time:
  end_time: 600.0              # assumption: longer than the discharge, which stops at 95 %
