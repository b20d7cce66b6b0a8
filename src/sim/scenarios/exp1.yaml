# exp1 — field trial 1 (Table I): three 5.5 × 4.2 × 5.0 m compartments in a row joined by large
# openings, δ_max 1.25 m, flight height capped at 3 m. Schema: docs/scenarios.md.
name: exp1
seed: 101
compartments:
  grid:
    rows: 1
    cols: 3
    length_m: 5.5
    width_m: 4.2
    height_m: 5.0
    plate_thickness_m: 0.02
openings:
  - all_neighbours: true
    type: large
    width_m: 2.0
    height_m: 3.0
    sill_m: 0.5
    corner_radius_m: 0.3
structure:
  longitudinals: {spacing_m: 0.75, profile: bulb, web_height_m: 0.22, flange_width_m: 0.04, flange_thickness_m: 0.02}
  web_frames: {spacing_m: 2.2, depth_m: 0.6, hole_length_m: 0.6, hole_height_m: 0.2, hole_spacing_m: 1.0}
  brackets: {leg_m: 0.3}
  stiffeners: {spacing_m: 0.75, depth_m: 0.15}
  anodes: {per_compartment: 4}
mission:
  start_position_m: [1.0, 2.1, 1.2]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 0.85
  max_flight_height_m: 3.0
# The OS0-64 of the field trials ran 512 columns at 10 Hz (its metadata: ../shared/data/ouster/rmf_os0_64.json).
sensors:
  lidar: {columns: 512}
