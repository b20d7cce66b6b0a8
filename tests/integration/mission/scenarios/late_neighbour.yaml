# Test scenario (issue 8): a 2 × 2 tank whose K3, the start's nearest neighbour, has no manhole in the wall
# it shares with K1: its only manhole is into K4. The robot looks at K1's wall, finds nothing, has no other
# visited neighbour of K3 to look from and gives K3 up; it goes on by K1 → K2 → K4, and on reaching K4 — a new
# neighbour of K3 — takes K3 up again and finds its manhole from there.
name: late_neighbour
seed: 23
compartments:
  grid:
    rows: 2
    cols: 2
    length_m: 3.4
    width_m: 2.6
    height_m: 2.5
    plate_thickness_m: 0.02
openings:
  - {between: [K1, K2], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15}
  - {between: [K2, K4], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15, offset_m: 0.3}
  - {between: [K3, K4], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15, offset_m: -0.3}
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
