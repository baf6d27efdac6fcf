# A user geometry (scene.family: gmsh): the eccentric quasi-2D hopper of cases/geometries/eccentric_hopper.geo,
# a 20 % fines glass-bead mixture discharging through a free orifice with the nonlocal fluidity law, the friction of the
# front and back walls of a 10 mm cell and the fines field. An example of bringing one's own equipment: the
# material is the DEM silo's (cases/dem_silo_flat.yaml), nothing here is calibrated for this shape.
scene:
  family: gmsh
  geometry:
    file: geometries/eccentric_hopper.geo   # relative to this file
    equipment: silo
    fill_level: 0.18       # assumption: 70 mm of air above the bed
  mesh:
    size: 0.004            # assumption: 2 coarse grains
    outlet_size: 0.0015    # assumption: resolves the flow over the 15 mm slot
material:
  density: 1413.0          # as cases/dem_silo_flat.yaml (glass beads, solid fraction 0.565)
  solid_fraction: 0.565
  diameter: 1.8e-3
  fine_diameter: 1.0e-3
  coarse_diameter: 2.0e-3
  mixture_diameter: true
  slip_ratio: 0.5          # rough walls
  side_wall_friction: 0.4
  air_viscosity: 1.0e-3    # conditioning, as the other silo cases
physics:
  rheology:
    law: nonlocal_fluidity # as cases/dem_silo_flat.yaml (mu_I rejected 149 of 2538 steps there)
  segregation: true
  segregation_params:
    omega0: 0.2
operation:
  outlet_mode: free
  planar_depth: 0.01       # assumption: a 10 mm cell
  stop_fraction: 1.0       # the flow ends the discharge
time:
  end_time: 20.0
  dt_max: 0.01
output:
  interval: 0.2
  samples_mode: equal_mass
  samples: 10
