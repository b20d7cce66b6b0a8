# sim18 — the simulated double-bottom tank of the paper (Sec. V): a 6 × 3 grid of 4.0 × 3.5 × 3.0 m
# compartments, every pair of neighbours joined by a 0.6 m wide × 0.8 m tall manhole. Schema: docs/scenarios.md.
name: sim18
seed: 18
compartments:
  grid:
    rows: 3              # along y
    cols: 6              # along x; compartments K1..K18, row by row
    length_m: 4.0        # x extent of every column
    width_m: 3.5         # y extent of every row
    height_m: 3.0
    plate_thickness_m: 0.02
openings:
  - all_neighbours: true
    type: manhole
    width_m: 0.6         # the paper: "height × width = 0.8 m × 0.6 m" (§V-A, Fig. 3)
    height_m: 0.8
    sill_m: 0.6
    corner_radius_m: 0.15
structure:
  longitudinals: {spacing_m: 0.7, profile: L, web_height_m: 0.2, flange_width_m: 0.08}
  web_frames: {spacing_m: 2.0, depth_m: 0.5, hole_length_m: 0.5, hole_height_m: 0.15, hole_spacing_m: 0.9}
  brackets: {leg_m: 0.25}
  stiffeners: {spacing_m: 0.8, depth_m: 0.12}
  anodes: {per_compartment: 3}
mission:
  start_position_m: [1.0, 1.75, 1.0]
  start_yaw_deg: 0
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  max_flight_height_m: 3.0
  inspect_labels: [plate, longitudinal, web_frame, bracket, stiffener, anode]
  inspect_floor: false
# The OS0-64 of the field trials ran 512 columns at 10 Hz (its metadata: ../shared/data/ouster/rmf_os0_64.json).
sensors:
  lidar: {columns: 512}
