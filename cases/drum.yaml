# Rotating drum, chapter 3 of the thesis (tables 3.1, 3.2), rolling regime at 0.3 rad/s.
scene:
  family: drum
  geometry:
    diameter: 0.2        # assumption (scenes.md): Fr = w^2 R/g = 9e-4 at 0.3 rad/s gives R = 0.1 m
    fill_fraction: 0.35  # thesis table 3.2
  mesh:                # uniform: in the tumbler frame the surface sweeps the whole section
    size: 0.006          # assumption: bulk size that keeps one revolution at minutes on 2 cores
material:
  density: 1500.0        # thesis table 3.2
  diameter: 0.9e-3       # thesis table 3.2
  friction: 0.5          # thesis table 3.1
  theta_star: 12.0       # thesis table 3.1
  eta0: 4.0              # thesis table 3.1
  k0: 4.0                # thesis table 3.1
  slip_ratio: 400.0      # thesis 3.2: "300 instead of 400" for the validation drum, so 400 here
                         # (table 3.1 prints 4; with theta_inertia 1, 4 gave a 1.5x thicker layer;
                         # with 0.1 the two agree within 10 % on a 9 mm screen: docs/validation.md)
physics:
  rheology:
    theta_inertia: 0.1   # T1c, calibrated on the drum: thesis table 3.3's mid-chord h/d and M_p (docs/model.md)
  segregation: false     # kinematic run: no omega field
operation:
  rotation_speed: 0.3    # thesis table 3.2
solver:                  # measured (benchmarks/speed.py --full, one revolution; docs/calibration.md#the-drum-cases-solver):
  flow_element: equal_order   # with the two below 94 s of CPU against Taylor-Hood's 318 s, h/d +0.65 d, angle -1.06 deg
                              # (at 1.2 rad/s its layer is thinner on coarse meshes: docs/running.md, drum_revolution)
  reuse_factorisation: true   # Newton-Krylov on the step's LU: 1766 LUs for 2851 Newton iterations (103 s without)
  petsc_options:
    snes_linesearch_type: basic   # the full Newton step: one residual per iteration instead of l2's three
time:
  end_time: 60.0         # thesis 3.2
