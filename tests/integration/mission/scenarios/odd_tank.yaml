# A layout of our own (issue 8: "any valid scenario file with a different layout"): a 2 × 3 tank with
# unequal columns and rows, manholes of the three sizes of the detector's tests (0.5 × 0.7, 0.6 × 0.8, 0.6 × 1.3 m),
# most off their walls' centres, one large opening, no opening at all between K2 and K5, and priors off by
# σ 0.1 m (centres) and 0.12 m (sizes). Flown with the program, not in CI (≈ 8 min): docs/mission.md, session 10.
name: odd_tank
seed: 29
compartments:
  grid:
    rows: 2
    cols: 3
    col_lengths_m: [3.6, 4.6, 3.2]
    row_widths_m: [3.0, 3.8]
    height_m: 3.2
    plate_thickness_m: 0.02
openings:
  - {between: [K1, K2], type: manhole, width_m: 0.5, height_m: 0.7, sill_m: 0.6, corner_radius_m: 0.1, offset_m: 0.4}
  - {between: [K2, K3], type: manhole, width_m: 0.6, height_m: 1.3, sill_m: 0.4, corner_radius_m: 0.15}
  - {between: [K1, K4], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.6, corner_radius_m: 0.15, offset_m: -0.6}
  - {between: [K3, K6], type: manhole, width_m: 0.5, height_m: 0.7, sill_m: 0.6, corner_radius_m: 0.1}
  - {between: [K4, K5], type: large, width_m: 1.6, height_m: 2.0}
  - {between: [K5, K6], type: manhole, width_m: 0.6, height_m: 1.3, sill_m: 0.5, corner_radius_m: 0.15, offset_m: 0.5}
structure:
  longitudinals: {spacing_m: 0.75, profile: L, web_height_m: 0.18, flange_width_m: 0.08}
  web_frames: {spacing_m: 2.2, depth_m: 0.45, hole_length_m: 0.45, hole_height_m: 0.14, hole_spacing_m: 0.9}
  brackets: {leg_m: 0.22}
  stiffeners: {spacing_m: 0.85, depth_m: 0.12}
  anodes: {per_compartment: 2}
mission:
  start_position_m: [1.2, 1.4, 1.0]
  start_yaw_deg: 30
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  blueprint_centre_error_m: 0.1
  blueprint_size_error_m: 0.12
