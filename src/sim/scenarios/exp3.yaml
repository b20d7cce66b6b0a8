# exp3 — field trial 3 (Table I): two 4.8 × 4.2 × 5.0 m compartments and a 4.8 × 2.0 × 3.0 m one in a
# row, joined by manholes of height × width = 1.3 × 0.6 m (the paper, §V-B3), δ_max 1.25 m, flight height capped at 3 m.
# Schema: docs/scenarios.md.
name: exp3
seed: 103
compartments:
  plate_thickness_m: 0.02
  list:
    - {id: K1, centre_m: [2.4, 2.1, 2.5], size_m: [4.8, 4.2, 5.0]}
    - {id: K2, centre_m: [7.22, 2.1, 2.5], size_m: [4.8, 4.2, 5.0]}
    - {id: K3, centre_m: [12.04, 2.1, 1.5], size_m: [4.8, 2.0, 3.0]}
openings:
  - {between: [K1, K2], type: manhole, width_m: 0.6, height_m: 1.3, sill_m: 0.6, corner_radius_m: 0.2}
  - {between: [K2, K3], type: manhole, width_m: 0.6, height_m: 1.3, sill_m: 0.6, corner_radius_m: 0.2}
structure:
  longitudinals: {spacing_m: 0.7, profile: L}
  web_frames: {spacing_m: 2.4, depth_m: 0.5}
  brackets: {}
  stiffeners: {spacing_m: 0.8}
  anodes: {per_compartment: 3}
mission:
  start_position_m: [1.0, 2.1, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 0.85
  max_flight_height_m: 3.0
# The OS0-64 of the field trials ran 512 columns at 10 Hz (its metadata: ../shared/data/ouster/rmf_os0_64.json).
sensors:
  lidar: {columns: 512}
