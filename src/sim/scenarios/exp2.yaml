# exp2 — field trial 2 (Table I): six 4.8 × 4.16 × 3.0 m compartments (2 × 3) joined by large
# openings, δ_max 1.5 m. Schema: docs/scenarios.md.
name: exp2
seed: 102
compartments:
  grid:
    rows: 2
    cols: 3
    length_m: 4.8
    width_m: 4.16
    height_m: 3.0
    plate_thickness_m: 0.02
openings:
  - all_neighbours: true
    type: large
    width_m: 1.6
    height_m: 1.6
    sill_m: 0.4
    corner_radius_m: 0.25
structure:
  longitudinals: {spacing_m: 0.7, profile: L}
  web_frames: {spacing_m: 2.4, depth_m: 0.5}
  brackets: {}
  stiffeners: {spacing_m: 0.8}
  anodes: {per_compartment: 4}
mission:
  start_position_m: [1.0, 2.08, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.5
  nominal_speed_mps: 0.85
  max_flight_height_m: 3.0
# The OS0-64 of the field trials ran 512 columns at 10 Hz (its metadata: ../shared/data/ouster/rmf_os0_64.json).
sensors:
  lidar: {columns: 512}
