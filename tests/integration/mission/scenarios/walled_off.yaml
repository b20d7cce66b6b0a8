# Test scenario (issue 8): the second compartment has no opening at all. The blueprint says it exists; the
# robot must give it up as unreachable with a clear reason and still come home, not hang.
name: walled_off
seed: 8
compartments:
  plate_thickness_m: 0.02
  list:
    - {id: A, centre_m: [1.5, 1.5, 1.25], size_m: [3.0, 3.0, 2.5]}
    - {id: B, centre_m: [4.52, 1.5, 1.25], size_m: [3.0, 3.0, 2.5]}
openings: []
structure:
  stiffeners: {spacing_m: 0.9}
mission:
  start_position_m: [1.0, 1.5, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
