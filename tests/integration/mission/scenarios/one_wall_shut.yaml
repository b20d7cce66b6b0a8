# Test scenario (issue 8): a 2 × 2 tank whose K2 has a manhole to K1 only (none in the wall it shares with
# K4). The robot reaches K4 by K1 → K3 → K4 and, looking for K2's manhole from K4 first (the nearest), finds
# none there: the next look must be from another visited neighbour of K2 (K1), not the same wall again.
name: one_wall_shut
seed: 17
compartments:
  grid:
    rows: 2
    cols: 2
    length_m: 3.4
    width_m: 2.6
    height_m: 2.5
    plate_thickness_m: 0.02
openings:
  - {between: [K1, K3], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15}
  - {between: [K3, K4], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15}
  - {between: [K1, K2], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15, offset_m: -0.3}
structure:
  longitudinals: {spacing_m: 0.8, profile: L}
  stiffeners: {spacing_m: 0.9}
mission:
  start_position_m: [1.0, 1.0, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  blueprint_centre_error_m: 0.05
  blueprint_size_error_m: 0.05
