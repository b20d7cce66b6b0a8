# Test scenario (issue 8): two compartments of different sizes in a row, joined by one manhole off the
# wall's centre, blueprint priors perturbed. Not one of the paper's layouts on purpose.
name: two_rooms
seed: 7
compartments:
  plate_thickness_m: 0.02
  list:
    - {id: A, centre_m: [1.8, 1.6, 1.4], size_m: [3.6, 3.2, 2.8]}
    - {id: B, centre_m: [5.82, 1.6, 1.4], size_m: [4.4, 3.2, 2.8]}
openings:
  - {between: [A, B], type: manhole, width_m: 0.6, height_m: 0.9, sill_m: 0.5, offset_m: 0.5, corner_radius_m: 0.15}
structure:
  longitudinals: {spacing_m: 0.8, profile: L}
  stiffeners: {spacing_m: 0.9}
  anodes: {per_compartment: 2}
mission:
  start_position_m: [1.0, 1.2, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  blueprint_centre_error_m: 0.1
  blueprint_size_error_m: 0.1
