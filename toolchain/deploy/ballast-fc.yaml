# ballast-fc configuration — installed as /etc/ballast/ballast-fc.yaml by the ballast-fc package.
# Check a change before restarting the service:  ballast-fc --check-config /etc/ballast/ballast-fc.yaml
# Every error names file:line:col, the key and the reason; unknown keys are errors. docs/deployment.md
# explains each section; src/fc/flight_config.hpp documents every field.

# Map snapshots (map.bt), stats.json and startup-report.txt. systemd's StateDirectory=ballast creates it.
data_dir: /var/lib/ballast

# Core classes. Empty: read each core's MIDR (Cortex-A73 = big, Cortex-A53 = little), which is right on
# the A311D2 whatever the numbering. On an x86 bench machine list them, e.g. big_cpus: "2-3", little_cpus: "0-1".
cores:
  big_cpus: ""
  little_cpus: ""

realtime:
  base_period_us: 2500      # 400 Hz base tick; every task rate below divides it
  lock_memory: true         # mlockall(MCL_CURRENT | MCL_FUTURE): needs LimitMEMLOCK=infinity
  thread_stack_kib: 512
  prefault_stack_kib: 128

# Ouster OS0-64 on UDP. Save the sensor's metadata once (it gives the beam angles and the ports):
#   curl -s http://os-<serial>.local/api/v1/sensor/metadata > /etc/ballast/ouster-metadata.json
lidar:
  metadata_file: /etc/ballast/ouster-metadata.json
  bind_address: 0.0.0.0
  # lidar_port: 7502        # default: the metadata's udp_port_lidar
  receive_imu: false        # the VN-100 is the deskew IMU
  body_to_lidar:            # the LiDAR frame in the body frame (FLU): measure it on the airframe
    translation_m: [0.0, 0.0, 0.12]
    rpy_deg: [0.0, 0.0, 0.0]
  silence_timeout_s: 0.5    # health: no scan for this long → hold position

# VectorNav VN-100 on a UART, binary output 1 at 800 Hz / rate_divisor.
imu:
  enabled: true
  device: /dev/ttyS1
  baud: 921600
  rate_divisor: 4           # 200 Hz
  silence_timeout_s: 0.1

# PX4 over MAVLink 2 on the TELEM2 UART (udp: {port, remote_address, remote_port} for SITL / the HIL rig).
autopilot:
  link: serial
  serial:
    device: /dev/ttyS2
    baud: 921600
  system_id: 1
  component_id: 191         # MAV_COMP_ID_ONBOARD_COMPUTER
  target_system: 1
  target_component: 1
  setpoint_rate_hz: 20      # PX4 leaves OFFBOARD below 2 Hz
  link_timeout_s: 3.0
  # Arm and switch to OFFBOARD on its own once guidance holds a setpoint. Off: a computer that boots with
  # the vehicle must not arm it; the mission layer (or an operator with a bench config) asks for it.
  request_offboard: false

# DroneCAN (battery and ESC status) over SocketCAN, or the HIL rig's local socket.
dronecan:
  enabled: false
  interface: can0
  node_id: 100

# The planners' voxel map, in the autopilot's local frame turned ENU (origin where PX4's EKF started).
# Memory: 10 bytes per voxel, twice (the live map and the logger's snapshot copy): these bounds at 0.05 m
# are 13 x 9 x 7 m with the margin, 6.6 M voxels, 2 x 66 MB, all locked in RAM.
map:
  resolution_m: 0.05
  bounds_min_m: [-6.0, -4.0, -0.5]
  bounds_max_m: [6.0, 4.0, 5.5]
  margin_m: 0.5
  max_range_m: 20.0
  min_range_m: 0.3          # propellers and frame
  snapshot_period_s: 10

guidance:
  nominal_speed_mps: 0.85   # the paper's field speed
  max_accel_mps2: 1.0
  max_yaw_rate_radps: 0.8
  max_lateral_accel_mps2: 1.0   # corners between short chords (rounded GVI corners): v <= sqrt(a * R)
  # Fly-through corners on arcs (half-width up to this, at most the tolerance inside the corner point), with the
  # centripetal acceleration and the yaw rate fed forward to PX4 (afx/afy/afz, yaw_rate). 0 = sharp corners.
  # The mission's flights (MissionConfig::corner_blend_m): sharp corners are overshot by more than the
  # planners' margin (docs/mission.md, session 10).
  corner_blend_m: 0.3
  corner_blend_tolerance_m: 0.04
  # The vehicle's offset across the path fed forward as velocity back onto it (1/s; PX4's MPC_XY_P adds its own).
  # 0 = off. The mission's manhole through flights and GVI flights use 2: check the damping in HIL first.
  cross_track_gain_per_s: 0.0
  # Braking into a stop (a waypoint the path must halt at) at no more than this (m/s²); 0 = max_accel_mps2.
  stop_accel_mps2: 0.0
  max_waypoints: 8192

# path_file: /var/lib/ballast/path.yaml   # waypoints: [{position_enu_m: [x, y, z], yaw_rad, stop, dwell_s}]

# The rate-group table (DESIGN §3). Rows with the same rate, core and priority share one thread.
tasks:
  - {name: lidar,     rate_hz: 200, core: little, priority: 90, budget_us: 2000}
  - {name: imu,       rate_hz: 400, core: little, priority: 91, budget_us: 500}
  - {name: autopilot, rate_hz: 100, core: little, priority: 85, budget_us: 1000}
  - {name: dronecan,  rate_hz: 10,  core: little, priority: 50, budget_us: 1000}
  - {name: guidance,  rate_hz: 50,  core: big,    priority: 80, budget_us: 2000}
  - {name: mapping,   rate_hz: 20,  core: big,    priority: 60, budget_us: 40000}
  - {name: health,    rate_hz: 10,  core: little, priority: 30, budget_us: 500}
  - {name: logger,    rate_hz: 1,   core: little, priority: 5,  budget_us: 900000, max_periods: 5}
