# Test scenario (traversal_axis_fitted): two compartments in a column joined by a 0.6 × 0.8 m manhole in the
# middle of their shared wall, the far one 2.6 m across, with one web frame (0.55 m deep) through both
# compartments' centres — so the manhole's axis lies in the web's plane: K2's far wall is 0.85 m beyond the 1.75 m
# exit point, and the web's ring on it 0.30 m beyond. Flown with the nominal exit the robot's turning box ended in the web
# (a random layout, session 17: a step clear on arrival, and a back-out 9 mm from it on the way home).
name: web_beyond
seed: 11
compartments:
  grid:
    rows: 2
    cols: 1
    length_m: 3.2
    row_widths_m: [3.2, 2.6]
    height_m: 2.6
    plate_thickness_m: 0.02
openings:
  - {between: [K1, K2], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.5, corner_radius_m: 0.1}
structure:
  longitudinals: {spacing_m: 0.8, profile: L}
  web_frames: {spacing_m: 2.4, depth_m: 0.55}
mission:
  start_position_m: [1.0, 1.0, 1.0]
  delta_min_m: 0.5
  delta_max_m: 1.25
  nominal_speed_mps: 1.0
  blueprint_centre_error_m: 0.05
  blueprint_size_error_m: 0.05
