# Test scenario (issue 8): two compartments side by side along y, joined by a large opening off the wall's
# centre (the Exp 1 / Exp 2 kind of passage, smaller), blueprint priors perturbed. Not one of the paper's
# layouts on purpose: the robot must find the opening's free window itself and transit through it.
name: open_rooms
seed: 11
compartments:
  plate_thickness_m: 0.02
  list:
    - {id: A, centre_m: [1.6, 1.5, 1.3], size_m: [3.2, 3.0, 2.6]}
    - {id: B, centre_m: [1.6, 4.52, 1.3], size_m: [3.2, 3.0, 2.6]}
openings:
  - {between: [A, B], type: large, width_m: 1.4, height_m: 1.7, sill_m: 0.3, offset_m: -0.5, corner_radius_m: 0.2}
structure:
  longitudinals: {spacing_m: 0.8, profile: L}
  stiffeners: {spacing_m: 0.9}
  anodes: {per_compartment: 1}
mission:
  start_position_m: [1.0, 1.0, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  max_flight_height_m: 2.2
  blueprint_centre_error_m: 0.1
  blueprint_size_error_m: 0.1
