# Test scenario (issue 8: "priors off by up to 0.3 m / 10 %"): a 2 × 2 tank of unequal compartments whose
# every prior is off by a fixed error, not a random one — centres 0.2–0.3 m off along one axis or two, sizes
# 10 % short or long (mission.blueprint_errors) — so the robot's walls, viewing points and GVI boxes all start
# from a drawing that is as wrong as the issue allows. Manholes K1-K2, K1-K3, K3-K4 (none between K2 and K4).
name: off_blueprint
seed: 31
compartments:
  grid:
    rows: 2
    cols: 2
    col_lengths_m: [3.4, 3.0]
    row_widths_m: [2.6, 3.0]
    height_m: 2.6
    plate_thickness_m: 0.02
openings:
  - {between: [K1, K2], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15, offset_m: 0.3}
  - {between: [K1, K3], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15, offset_m: -0.4}
  - {between: [K3, K4], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.15}
structure:
  longitudinals: {spacing_m: 0.8, profile: L}
  stiffeners: {spacing_m: 0.9}
mission:
  start_position_m: [1.2, 1.2, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  blueprint_errors:
    - {compartment: K1, centre_offset_m: [0.3, 0.0, 0.0], size_scale: [0.9, 1.0, 1.0]}
    - {compartment: K2, centre_offset_m: [0.0, 0.3, 0.1], size_scale: [0.9, 1.1, 1.0]}
    - {compartment: K3, centre_offset_m: [-0.3, -0.2, 0.0], size_scale: [1.1, 0.9, 1.1]}
    - {compartment: K4, centre_offset_m: [0.2, 0.3, -0.1], size_scale: [0.9, 0.9, 0.9]}
