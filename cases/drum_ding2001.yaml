# Validation drum of thesis 3.3.1, the conditions of Ding et al. (2001) (thesis table 3.2).
scene:
  family: drum
  geometry:
    diameter: 0.4          # thesis 3.2 (Ding et al. 2001)
    fill_fraction: 0.10    # thesis table 3.2
  mesh:
    size: 0.008            # assumption: a 10 % bed is ~40 mm deep; refine at the surface and wall
    wall_size: 0.004       # assumption
    transition: 0.03       # assumption
material:
  density: 1600.0          # thesis table 3.2
  diameter: 1.5e-3         # thesis table 3.2
  slip_ratio: 300.0        # thesis 3.2: lambda/d = 300 for the validation
physics:
  rheology:
    theta_inertia: 0.1   # T1c, calibrated on the drum: thesis table 3.3's mid-chord h/d and M_p (docs/model.md)
operation:
  rotation_speed: 0.17     # thesis table 3.2
time:
  end_time: 60.0           # thesis 3.2
output:
  profile_fractions: [0.2, 0.5, 0.62, 0.8]   # thesis 3.2: Ding et al. measured the profile at 0.62 L
  # data: ding2001_profile.csv   # a measured profile (columns fraction, depth, u_parallel; '#' source line)
