name: drum
scene:
  family: drum
  regime: null
  axisymmetric: false
  geometry:
    diameter: 0.2
    fill_fraction: 0.35
  mesh:
    size: 0.015
    wall_size: null
    outlet_size: null
    surface_size: null
    transition: 0.02
    max_cells: 300000
material:
  density: 1500.0
  diameter: 0.0009
  fine_diameter: null
  coarse_diameter: null
  solid_fraction: 0.6
  mixture_diameter: false
  friction: 0.5
  theta_star: 12.0
  eta0: 4.0
  k0: 4.0
  slip_ratio: 400.0
  side_wall_friction: null
  side_wall_slip_speed: 0.001
  air_density: 1.2
  air_viscosity: 1.8e-05
  air_bulk_viscosity: 1.8e-05
  air_relief_fraction: 0.05
physics:
  flow: true
  temperature: true
  fluidity: false
  interface: true
  segregation: false
  gravity: 9.81
  coriolis: false
  centrifugal: false
  rheology:
    law: artoni_theta
    mu_s: 0.38
    mu_2: 0.64
    I_0: 0.279
    interface_pressure_band: 2.0
    eta_max: 100000.0
    eta_min: 1.0
    shear_rate_floor: 0.001
    theta_min: 0.05
    pressure_floor: null
    theta_upwind_factor: 0.5
    theta_initial: 1.2
    theta_inertia: 0.1
    mu_infinity: 0.0
    regularisation: barker_gray
    regularisation_alpha: 1.9
    nonlocal_amplitude: 0.48
    fluidity_mass: lumped
    yield_smoothing: 0.01
  interface_params:
    thickness: 0.0075
    reinit_speed: null
    reinit_speed_min: 0.0025
    normal_regularisation: 0.001
    escape_speed: null
  segregation_params:
    omega0: 0.2
    diffusivity: 0.0
    shear_diffusion: 0.0
    upwind_factor: 0.5
    stabilisation: streamline_diffusion
    interface_transport: volume
    shock_capturing: 0.0
    crosswind_factor: 0.1
    phase_floor: 0.05
    percolation:
      law: thesis_K_of_omega
      K: 2.0
      K_T: -2.4
      K_S: 7.9
      exponent: 1.5
      A: 0.7
      k: 1.2
      m: 3.0
      void_fraction: 0.4
      A_b: -8.0
      C_S: 0.26
      B: 0.3744
      C: 0.2712
      E: 2.0957
      concentration: one_minus_omega
operation:
  rotation_speed: 0.3
  frame: tumbler
  outlet_mode: rate
  outlet_rate: null
  planar_depth: null
  beverloo_C: 0.58
  beverloo_k: 1.5
  outlet_profile_exponent: 8.0
  outlet_ramp: 0.5
  stages:
  - discharge
  fill_rate: null
  fill_width: null
  fill_centre: 0.0
  fill_omega: null
  rest_time: 1.0
  stop_fraction: 0.95
  stop_when_sampled: false
  stall_fraction: 0.02
  stall_window: 1.0
time:
  end_time: 0.2
  dt_initial: 0.001
  dt_min: 1.0e-06
  dt_max: 0.05
  cfl: null
  growth: 1.25
  cut: 0.5
  target_iterations: 4
  error_tolerance: null
output:
  directory: null
  interval: 0.1
  fields:
  - u
  - u_lab
  - p
  - theta
  - phi
  - eta
  - shear_rate
  - inertial_number
  checkpoint_steps: 50
  checkpoint_minutes: 10.0
  samples_mode: fixed_volume
  samples: 18
  sample_volume: 5.5e-05
  data: null
  profile_fractions:
  - 0.2
  - 0.5
  - 0.8
solver:
  quadrature_degree: 4
  coupling: split
  flow_element: taylor_hood
  pspg_scale: 1.0
  nitsche_penalty: 1000.0
  nitsche_viscosity: granular
  max_speed: null
  max_acceleration: 20000.0
  theta_floor: -0.5
  fraction_tolerance: 0.05
  fines_volume_bound: 0.5
  predictor: true
  min_iterations: 1
  viscosity_derivative: 1.0
  air_relief_lagged: true
  linear_solver: fieldsplit
  fieldsplit_rtol: 1.0e-05
  fieldsplit_max_iterations: 200
  reuse_factorisation: false
  refactor_iterations: 3
  krylov_max_iterations: 30
  krylov_rtol: 0.0001
  max_iterations: 25
  divergence_tolerance: 100.0
  atol: 1.0e-06
  rtol: 1.0e-06
  update_tolerance: 1.0e-10
  petsc_options:
    snes_linesearch_type: l2
    fieldsplit_flow_pc_type: lu
