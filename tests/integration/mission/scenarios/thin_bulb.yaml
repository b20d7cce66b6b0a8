# thin_bulb — `ballast-sim random --seed 42` (session 18): in K4 a ceiling longitudinal's bulb, 0.2 m deep, is lost from
# the 0.1 m map for 0.6 m of its length (rays pass beside its lower edge), and a GVI viewpoint is planned under it
# (MissionSitl.ThePathGuardStopsAFlightTheMapSaysIsFreeShortOfAStructureItLost).
name: thin_bulb
seed: 42
compartments:
  grid:
    rows: 2
    cols: 2
    col_lengths_m: [3.01, 4.88]
    row_widths_m: [2.73, 3.76]
    height_m: 3.06
    plate_thickness_m: 0.02
openings:
  - {between: [K3, K4], type: manhole, width_m: 0.70, height_m: 0.80, sill_m: 0.47, corner_radius_m: 0.10, offset_m: -0.24}
  - {between: [K2, K4], type: manhole, width_m: 0.65, height_m: 0.70, sill_m: 0.75, corner_radius_m: 0.10, offset_m: -0.49}
  - {between: [K1, K2], type: manhole, width_m: 0.65, height_m: 1.30, sill_m: 0.44, corner_radius_m: 0.10, offset_m: 0.02}
structure:
  longitudinals: {spacing_m: 0.71, profile: bulb}
  web_frames: {spacing_m: 2.75, depth_m: 0.47}
  brackets: {}
  stiffeners: {spacing_m: 0.80}
  anodes: {per_compartment: 3}
mission:
  start_position_m: [1.08, 1.03, 1.00]
  start_yaw_deg: -161
  delta_min_m: 0.5
  delta_max_m: 1.50
  nominal_speed_mps: 1.00
  blueprint_errors:
    - {compartment: K2, centre_offset_m: [0.14, 0.25, -0.08], size_scale: [1.02, 0.99, 1.01]}
sensors:
  lidar: {columns: 512}
