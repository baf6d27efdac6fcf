# Symmetric double cone tumbler, chapter 3 (section through the cone axis, rotation about its centre).
scene:
  family: sdc
  geometry:
    cylinder_diameter: 0.16  # thesis chapter 4 mixer
    cylinder_length: 0.04    # assumption (scenes.md): gives ~1.86 L in 3D, the chapter 4 volume
    cone_half_angle: 45.0    # assumption (scenes.md): figure 3.2 dimensions lost
    opening: 0.025           # assumption (scenes.md)
    fill_fraction: 0.35      # thesis table 3.2
  mesh:                # uniform: in the tumbler frame the surface sweeps the whole section
    size: 0.006              # assumption: as the drum
material:
  density: 1500.0            # thesis table 3.2
  diameter: 0.9e-3           # thesis table 3.2
  slip_ratio: 400.0          # thesis 3.2, as cases/drum.yaml
physics:
  rheology:
    theta_inertia: 0.1   # T1c, calibrated on the drum: thesis table 3.3's mid-chord h/d and M_p (docs/model.md)
operation:
  rotation_speed: 0.3        # thesis table 3.2
solver:                      # cases/drum.yaml's solver; measured (benchmarks/speed.py --full --scenes sdc, the 60 s;
                             # docs/calibration.md#the-drum-cases-solver): 95 s of CPU against Taylor-Hood's 370 s,
                             # h/d +0.49 d, angle -0.29 deg (the adc's moved 5.6 d: it stays on Taylor-Hood)
  flow_element: equal_order
  reuse_factorisation: true
  petsc_options:
    snes_linesearch_type: basic
time:
  end_time: 60.0             # thesis 3.2
