#pragma once
// A simulation scenario: the tank (compartments, openings, internal structure, meshes), the priors
// handed to the robot, the mission limits and the sensor/vehicle models. Loaded from YAML and
// validated (docs/scenarios.md is the schema); every error names the file, line, key path and reason.
//
// Frames: world ENU in metres. Compartments are axis-aligned boxes given by their *interior*
// (the free space between the inner faces of the plates). Walls stand between the interiors of
// neighbouring compartments; rows of a grid run along y, columns along x.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "core/time.hpp"

namespace ballast::sim {

/// Semantic label of a surface; every triangle and surface sample carries one.
enum class Label : std::uint8_t { kPlate = 0, kLongitudinal, kWebFrame, kBracket, kStiffener, kAnode };
inline constexpr std::size_t kLabelCount = 6;
/// "plate", "longitudinal", ... (the spelling used in scenario files).
const char* label_name(Label label);
std::optional<Label> label_from_name(const std::string& name);

/// An axis-aligned box. Invariant (when non-empty): min <= max component-wise.
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();

  static Aabb from_centre_size(const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
    return {centre - 0.5 * size, centre + 0.5 * size};
  }
  [[nodiscard]] Eigen::Vector3d centre() const { return 0.5 * (min + max); }
  [[nodiscard]] Eigen::Vector3d size() const { return max - min; }
  [[nodiscard]] bool contains(const Eigen::Vector3d& p, double margin = 0.0) const {
    return (p.array() >= min.array() - margin).all() && (p.array() <= max.array() + margin).all();
  }
  /// True when the interiors overlap (touching faces do not count).
  [[nodiscard]] bool overlaps(const Aabb& o, double tolerance = 0.0) const {
    return (min.array() < o.max.array() - tolerance).all() && (o.min.array() < max.array() - tolerance).all();
  }
  [[nodiscard]] double volume() const {
    const Eigen::Vector3d s = size().cwiseMax(0.0);
    return s.x() * s.y() * s.z();
  }
  [[nodiscard]] Aabb expanded(double margin) const {
    return {(min.array() - margin).matrix(), (max.array() + margin).matrix()};
  }
};

struct Compartment {
  std::string id;
  Aabb interior;                   ///< free space inside the plates, world ENU, m
  double plate_thickness_m = 0.0;  ///< of its floor, ceiling and outer walls
};

enum class OpeningKind : std::uint8_t { kManhole, kLarge };

/// An opening in the wall shared by two neighbouring compartments.
struct Opening {
  OpeningKind kind = OpeningKind::kManhole;
  std::size_t a = 0;  ///< compartment index (the one with the smaller coordinate along `axis`)
  std::size_t b = 0;
  double width_m = 0;
  double height_m = 0;
  double offset_m = 0;  ///< centre along the wall, from the centre of the shared wall segment
  double sill_m = 0;    ///< bottom edge above the higher of the two floors
  double corner_radius_m = 0;
  // Derived on load:
  int axis = 0;                                        ///< wall normal: 0 = x, 1 = y
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  ///< centre of the hole in the wall mid-plane
  double wall_min_m = 0;                               ///< the wall slab along `axis`: a's face ...
  double wall_max_m = 0;                               ///< ... to b's face
  /// The hole as a box through the wall (exactly the wall thickness along `axis`).
  [[nodiscard]] Aabb hole_box() const;
  /// Unit vector from a to b.
  [[nodiscard]] Eigen::Vector3d normal_a_to_b() const {
    return axis == 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  }
};

enum class ProfileKind : std::uint8_t { kL, kBulb };

struct LongitudinalSpec {
  double spacing_m = 0.7;
  ProfileKind profile = ProfileKind::kL;
  double web_height_m = 0.2;
  double web_thickness_m = 0.01;
  double flange_width_m = 0.08;  ///< L: flange width; bulb: bulb width
  double flange_thickness_m = 0.015;
  bool on_floor = true;
  bool on_ceiling = true;
  bool on_side_walls = true;  ///< the walls whose normal is ±y
};

struct WebFrameSpec {
  double spacing_m = 2.0;
  double depth_m = 0.35;
  double thickness_m = 0.012;
  double hole_length_m = 0.45;  ///< lightening holes (0 = none)
  double hole_height_m = 0.12;
  double hole_spacing_m = 0.9;
  double cutout_clearance_m = 0.025;  ///< around longitudinals passing through
};

struct BracketSpec {
  double leg_m = 0.25;
  double thickness_m = 0.01;
};

struct StiffenerSpec {
  double spacing_m = 0.8;
  double depth_m = 0.12;
  double thickness_m = 0.012;
};

struct AnodeSpec {
  int per_compartment = 4;
  Eigen::Vector3d size_m{0.6, 0.12, 0.1};  ///< length, width, height off the plate
};

struct StructureSpec {
  std::optional<LongitudinalSpec> longitudinals;
  std::optional<WebFrameSpec> web_frames;
  std::optional<BracketSpec> brackets;
  std::optional<StiffenerSpec> stiffeners;
  std::optional<AnodeSpec> anodes;
  double access_depth_m = 1.0;   ///< structure is kept out of this depth in front of each opening
  double access_margin_m = 0.1;  ///< ... and this margin around it
};

struct MeshSpec {
  std::filesystem::path file;  ///< absolute (relative paths resolve against the scenario file)
  Label label = Label::kPlate;
  double scale = 1.0;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_rpy_deg = Eigen::Vector3d::Zero();
};

/// What the robot is told before the mission (DESIGN §1: the 2-D blueprint).
struct BlueprintCompartment {
  std::string id;
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
};
struct BlueprintConnection {
  std::string a, b;
  OpeningKind kind = OpeningKind::kManhole;
};
struct Blueprint {
  std::vector<BlueprintCompartment> compartments;
  std::vector<BlueprintConnection> connections;
};

/// A fixed error of one compartment's blueprint prior (after the seeded σ errors): a test can put a prior off
/// by exactly what a surveyor's drawing may be off by (issue 8: up to 0.3 m and 10 %).
struct BlueprintError {
  std::string compartment;
  Eigen::Vector3d centre_offset_m = Eigen::Vector3d::Zero();  ///< added to the prior's centre
  Eigen::Vector3d size_scale = Eigen::Vector3d::Ones();       ///< multiplies the prior's size, per axis
};

struct MissionSpec {
  Eigen::Vector3d start_position_m = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0;
  double delta_min_m = 0.5;
  double delta_max_m = 1.25;
  double nominal_speed_mps = 1.0;
  double max_flight_height_m = 1e9;              ///< cap on the robot centre's z (world), m
  std::vector<Label> inspect_labels;             ///< V_C
  bool inspect_floor = false;                    ///< floor plates are in V_C only when true
  double blueprint_centre_error_m = 0.0;         ///< σ of the perturbation of the blueprint centres
  double blueprint_size_error_m = 0.0;           ///< σ of the perturbation of the blueprint sizes
  std::vector<BlueprintError> blueprint_errors;  ///< fixed errors of named compartments' priors
};

struct LidarSpec {
  std::filesystem::path metadata;  ///< Ouster metadata JSON (beam angles)
  int columns = 1024;
  int rate_hz = 10;
  double range_noise_sigma_m = 0.01;
  double min_range_m = 0.3;
  double max_range_m = 50.0;
  Eigen::Vector3d mount_xyz_m{0.0, 0.0, 0.1};  ///< sensor frame in the body (FLU)
  Eigen::Vector3d mount_rpy_deg = Eigen::Vector3d::Zero();
};

/// At the body origin (no lever arm). VN-100 defaults from its datasheet (VectorNav VN-100 rugged, rev. 2.x): accel
/// noise density 0.14 mg/√Hz, gyro 0.0035 °/s/√Hz; bias instability 0.04 mg and 10 °/h used as random-walk scale.
struct ImuSpec {
  double rate_hz = 400;
  double accel_noise_density = 0.14e-3 * 9.80665;                           ///< m/s²/√Hz
  double gyro_noise_density = 0.0035 * 3.14159265358979 / 180.0;            ///< rad/s/√Hz
  double accel_bias_walk = 0.04e-3 * 9.80665 / 10.0;                        ///< m/s²·/√s
  double gyro_bias_walk = 10.0 / 3600.0 * 3.14159265358979 / 180.0 / 10.0;  ///< rad/s/√s
};

struct CameraSpec {
  double rate_hz = 10;
  double hfov_deg = 85;
  double vfov_deg = 64;
  double pitch_up_deg = 0;  ///< optical axis elevation above the body x axis (positive up)
  Eigen::Vector3d mount_xyz_m{0.12, 0.0, 0.0};
};

struct OdometrySpec {
  double rate_hz = 50;
  double position_noise_sigma_m = 0.0;
  double yaw_noise_sigma_rad = 0.0;
};

/// PX4-like multirotor (mc_pos_control defaults where one exists: MPC_XY_P 0.95, MPC_Z_P 1.0,
/// MPC_XY_VEL_P_ACC 1.8, MPC_XY_VEL_I_ACC 0.4, MPC_XY_VEL_D_ACC 0.2, MPC_Z_VEL_P_ACC 4.0,
/// MPC_Z_VEL_I_ACC 2.0, MPC_TILTMAX_AIR 45°).
struct VehicleSpec {
  double physics_rate_hz = 400;
  double mass_kg = 1.45;
  Eigen::Vector3d box_size_m{0.38, 0.38, 0.24};
  double max_speed_xy_mps = 2.0;
  double max_speed_up_mps = 1.0;
  double max_speed_down_mps = 1.0;
  double max_accel_xy_mps2 = 3.0;
  double max_accel_z_mps2 = 3.0;
  double max_tilt_deg = 35;
  double max_yaw_rate_deg_s = 60;
  double position_gain_xy = 0.95;
  double position_gain_z = 1.0;
  double velocity_p_xy = 1.8;
  double velocity_i_xy = 0.4;
  double velocity_d_xy = 0.2;
  double velocity_p_z = 4.0;
  double velocity_i_z = 2.0;
  double velocity_d_z = 0.0;
  double attitude_time_constant_s = 0.08;  ///< first-order tilt response
  double thrust_time_constant_s = 0.03;    ///< motor spin-up
  double yaw_gain = 2.8;                   ///< MC_YAW_P
  double drag_per_s = 0.25;                ///< linear drag, a = -k v
  double disturbance_accel_sigma_mps2 = 0.05;
  double disturbance_time_constant_s = 0.5;
  double contact_tolerance_m = 5e-4;  ///< distances at or below this are contact
};

/// 4S 5000 mAh; endurance ≈ capacity·voltage / hover power ≈ 74 Wh / 420 W ≈ 10.6 min (DESIGN §1: ≈ 10 min).
struct BatterySpec {
  double capacity_mah = 5000;
  int cells = 4;
  double hover_power_w = 420;
  double speed_power_w_per_mps2 = 20;  ///< extra draw ∝ speed²
  double reserve_fraction = 0.2;
};

struct GroundTruthSpec {
  double sample_density_per_m2 = 100;  ///< surface samples per m² of every label
  double pose_grid_m = 0.25;           ///< candidate camera poses for the inspectable set
  double pose_clearance_m = 0.1;       ///< candidate poses keep this much clearance to the world
  /// Headings tried at every candidate pose, this far apart: the robot box turned to the heading must keep
  /// pose_clearance_m, and the camera on its mount at that heading must see the sample in its frustum (the camera
  /// is fixed to the body). 0 = the definition before session 13: the yaw free, the box axis-aligned and the camera
  /// at the body origin, looking at the sample with only its vertical field checked (optimistic: it counts views
  /// the turned body could not take).
  double pose_yaw_step_deg = 15;
};

struct Scenario {
  std::string name;
  std::filesystem::path file;  ///< where it was loaded from ("" for text)
  std::uint64_t seed = 1;
  std::vector<Compartment> compartments;
  std::vector<Opening> openings;
  bool generated_geometry = true;
  StructureSpec structure;
  std::vector<MeshSpec> meshes;
  MissionSpec mission;
  LidarSpec lidar;
  ImuSpec imu;
  CameraSpec camera;
  OdometrySpec odometry;
  VehicleSpec vehicle;
  BatterySpec battery;
  GroundTruthSpec ground_truth;

  /// Index of the compartment with this id, if any.
  [[nodiscard]] std::optional<std::size_t> find(const std::string& id) const;
  /// Index of the compartment whose interior holds `p` (within `margin`), if any.
  [[nodiscard]] std::optional<std::size_t> compartment_at(const Eigen::Vector3d& p, double margin = 0.0) const;
  /// The bounding box of every interior, walls included.
  [[nodiscard]] Aabb bounds() const;
  /// Why the robot cannot start (and land) at `p`: its box does not fit inside a compartment, or `p` is above
  /// the height cap. Empty when it can (the check of mission.start_position_m, and of ballast-mission --entry).
  [[nodiscard]] std::string start_problem(const Eigen::Vector3d& p) const;
  /// The priors handed to the robot, perturbed by the scenario's blueprint errors (seeded).
  [[nodiscard]] Blueprint blueprint() const;
};

/// The folder holding the built-in scenarios (src/sim/scenarios in the source tree, or
/// $BALLAST_SCENARIO_DIR when set).
std::filesystem::path builtin_scenario_dir();
/// The names of the built-in scenarios, sorted.
std::vector<std::string> builtin_scenario_names();
/// `name_or_path` is a built-in name (e.g. "sim18") or a path to a YAML file.
std::filesystem::path resolve_scenario(const std::string& name_or_path);

/// Loads and validates a scenario file. All problems are reported at once, one per line.
Result<Scenario> load_scenario(const std::filesystem::path& path);
/// Same, from text; `name` stands in for the file in messages, relative paths resolve from `base_dir`.
Result<Scenario> parse_scenario(const std::string& text, const std::string& name,
                                const std::filesystem::path& base_dir = {});

}  // namespace ballast::sim
