# Short silo in funnel flow, chapter 5 (after Ketterhagen et al. 2007, ASTM D6940-style hopper).
scene:
  family: silo
  regime: funnel
  axisymmetric: true           # assumption: the hopper is a body of revolution (thesis ran planar 2D)
  geometry:
    diameter: 0.1              # assumption (scenes.md): figure 5.1 dimensions lost
    cylinder_height: 0.2         # assumption: room for the fill plus air
    hopper_half_angle: 60.0       # assumption (scenes.md)
    outlet_width: 0.012           # assumption (scenes.md): Beverloo gives about the imposed rate
    fill_level: 0.153            # assumption: ~1 L of fill, 18 samples of 55 ml are discharged
  mesh:
    size: 0.004                # assumption: default resolution
    outlet_size: 0.0015        # assumption: resolves the outlet shear zone
    transition: 0.03           # assumption
material:
  air_viscosity: 1.0e-3        # assumption: the end of a discharge drove air at 1.8e-5 Pa s to 20 m/s (measured);
                               # 1e-3 moved the funnel outlet curve by NRMSE 0.03 %
  density: 1450.0              # thesis table 5.1
  diameter: 1.7e-3             # assumption: mass-weighted mean of d_c and d_f at omega0 = 0.2
  fine_diameter: 1.16e-3       # thesis table 5.1 (size ratio 1.9)
  coarse_diameter: 2.24e-3     # thesis table 5.1
  mixture_diameter: true       # thesis 5.3: the rheology uses the mean diameter
  eta0: 0.2                    # thesis 5.3
physics:
  segregation: true
  segregation_params:
    omega0: 0.2                # thesis 5.4.1
    percolation:
      law: thesis_K_of_omega   # thesis eq. 5.1 with the fit K = 7.9 (1 - omega) - 2.4
operation:
  outlet_mode: rate
  outlet_rate: 2.2e-5           # thesis 5.2
  stop_when_sampled: true       # the 18 samples are the case's answer (thesis 5.4.1): what flows after the
                                # 18th is not simulated (docs/calibration.md#operation-stop-when-sampled)
time:
  end_time: 120.0              # assumption: longer than the discharge, which stops at its 18th sample
