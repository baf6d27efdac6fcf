# A small planar funnel silo filled before its discharge (operation.stages): it starts empty, is fed on its
# axis until the bed below the fill level is in, rests, then discharges through its free orifice. The heap
# the feed builds (heap.json, plots/heap.png) is the discharge's initial state. Coarse, to show the stages.
scene:
  family: silo
  regime: funnel
  axisymmetric: false
  geometry:
    diameter: 0.1              # assumption: a small cell
    cylinder_height: 0.1       # assumption
    hopper_half_angle: 60      # as cases/silo_funnel.yaml
    outlet_width: 0.012        # as cases/silo_funnel.yaml
    fill_level: 0.06           # the fill stage feeds the bed below this level
  mesh:
    size: 0.005                # assumption: coarse
    outlet_size: 0.003         # assumption
material:
  density: 1500.0              # assumption: glass beads
  diameter: 1.0e-3             # assumption
  fine_diameter: 0.7e-3        # assumption (size ratio 2)
  coarse_diameter: 1.4e-3      # assumption
  air_viscosity: 1.0e-3        # as the thesis silo cases: conditioning
physics:
  rheology:
    law: nonlocal_fluidity     # the schema's glass-bead constants
  segregation: true
operation:
  stages: [fill, rest, discharge]
  fill_rate: 5.0e-5            # assumption: m^3/s, the fill lasts about 1 s
  fill_width: 0.012            # assumption: a feed as wide as the outlet, on the axis
  rest_time: 0.5               # assumption
  outlet_mode: free            # the flow sets the rate and ends the discharge
  planar_depth: 0.01           # assumption: a 10 mm deep cell
  stop_fraction: 1.0           # the flow ends the discharge
time:
  end_time: 8.0                # assumption: longer than the discharge
output:
  interval: 0.1
  samples_mode: equal_mass
  samples: 10
