# Test scenario (issue 8, session 18): random layout seed 46's first two compartments (`ballast-sim random --seed 46`,
# K3 and its opening dropped). The 1.24 × 1.73 m large opening between K1 and K2 is wider than the manhole detector's
# size window (1.2 m) and, on the 0.1 m map, narrower than a window with the transit clearance (1.08 m of box): the
# robot gave K2 up until a window is also looked for with less clearance
# (MissionSitl.ALargeOpeningNarrowerThanTheTransitClearanceIsFlownSlowlyThroughItsWindow).
name: narrow_opening
seed: 46
compartments:
  grid:
    rows: 1
    cols: 2
    col_lengths_m: [3.42, 5.29]
    row_widths_m: [3.68]
    height_m: 3.04
    plate_thickness_m: 0.02
openings:
  - {between: [K1, K2], type: large, width_m: 1.24, height_m: 1.73, sill_m: 0.30, corner_radius_m: 0.20}
structure:
  longitudinals: {spacing_m: 0.73, profile: bulb}
  web_frames: {spacing_m: 2.68, depth_m: 0.40}
  brackets: {}
  stiffeners: {spacing_m: 0.91}
  anodes: {per_compartment: 4}
mission:
  start_position_m: [1.00, 2.41, 1.00]
  start_yaw_deg: -38
  delta_min_m: 0.5
  delta_max_m: 1.50
  nominal_speed_mps: 0.85
  blueprint_errors:
    - {compartment: K1, centre_offset_m: [-0.22, 0.16, -0.05], size_scale: [0.96, 0.90, 1.05]}
sensors:
  lidar: {columns: 512}
