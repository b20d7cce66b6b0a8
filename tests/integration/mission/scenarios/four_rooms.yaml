# Test scenario (issue 8): a 2 × 2 grid of small compartments, every pair of neighbours joined by a manhole,
# priors perturbed. With a small battery the sorties leave a compartment explored but not inspected, reached
# through a passage that is two hops away from where the robot next stands beside it (mission_sitl_test.cpp).
name: four_rooms
seed: 11
compartments:
  grid:
    rows: 2
    cols: 2
    length_m: 3.2
    width_m: 2.8
    height_m: 2.6
    plate_thickness_m: 0.02
openings:
  - {all_neighbours: true, type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15}
structure:
  longitudinals: {spacing_m: 0.8, profile: L}
  stiffeners: {spacing_m: 0.9}
  anodes: {per_compartment: 1}
mission:
  start_position_m: [1.0, 1.0, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  blueprint_centre_error_m: 0.05
  blueprint_size_error_m: 0.05
