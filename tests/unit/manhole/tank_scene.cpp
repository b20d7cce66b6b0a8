#include "tank_scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "support/paths.hpp"

namespace ballast::test {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Exit distance of a ray that starts inside the box [lo, hi]; `axis` receives the face's axis and
/// `positive` whether it is the upper face.
double exit_inside(const double o[3], const double d[3], const double lo[3], const double hi[3], int& axis,
                   bool& positive) {
  double best = kInf;
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0.0) {
      const double t = (hi[k] - o[k]) / d[k];
      if (t < best) best = t, axis = k, positive = true;
    } else if (d[k] < 0.0) {
      const double t = (lo[k] - o[k]) / d[k];
      if (t < best) best = t, axis = k, positive = false;
    }
  }
  return best;
}

/// Entry distance of a ray into a solid box (slab method), +inf when it misses or starts inside.
double enter_solid(const double o[3], const double d[3], const SolidBox& box) {
  double t_near = -kInf;
  double t_far = kInf;
  for (int k = 0; k < 3; ++k) {
    const double lo = box.min_m[k];
    const double hi = box.max_m[k];
    if (d[k] == 0.0) {
      if (o[k] < lo || o[k] > hi) return kInf;
      continue;
    }
    double t0 = (lo - o[k]) / d[k];
    double t1 = (hi - o[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return kInf;
  }
  if (t_near <= 0.0) return kInf;
  return t_near;
}

Eigen::Vector3d abs_rotated(const Eigen::Quaterniond& q, const Eigen::Vector3d& size) {
  return (q.toRotationMatrix().cwiseAbs() * size);
}

}  // namespace

bool RoundedHole::contains(double y, double z) const {
  const double ay = std::abs(y - centre_y_m);
  const double az = std::abs(z - centre_z_m);
  const double hw = 0.5 * width_m;
  const double hh = 0.5 * height_m;
  if (ay > hw || az > hh) return false;
  const double ex = ay - (hw - corner_radius_m);
  const double ez = az - (hh - corner_radius_m);
  if (ex > 0.0 && ez > 0.0) return ex * ex + ez * ez <= corner_radius_m * corner_radius_m;
  return true;
}

double TankScene::cast(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction_world) const {
  const Pose wall_from_world = world_from_wall.inverse();
  const Eigen::Vector3d o = wall_from_world.transform(origin_world);
  const Eigen::Vector3d d = wall_from_world.orientation * direction_world;
  return cast_wall(o.data(), d.data());
}

double TankScene::cast_wall(const double o[3], const double d[3]) const {
  const double hw = 0.5 * width_m;
  double hit = kInf;
  int axis = 0;
  bool positive = false;
  const double current_lo[3] = {-current_length_m, -hw, 0.0};
  const double current_hi[3] = {0.0, hw, height_m};
  const double t_exit = exit_inside(o, d, current_lo, current_hi, axis, positive);
  if (axis == 0 && positive) {
    const double qy = o[1] + t_exit * d[1];
    const double qz = o[2] + t_exit * d[2];
    const RoundedHole* hole = nullptr;
    for (const auto& h : holes) {
      if (h.contains(qy, qz)) hole = &h;
    }
    if (hole == nullptr) {
      hit = t_exit;  // the plate's front face
    } else {
      const double t_back = (plate_thickness_m - o[0]) / d[0];
      if (!hole->contains(o[1] + t_back * d[1], o[2] + t_back * d[2])) {
        hit = t_back;  // grazes the hole's rim inside the plate
      } else if (next_returns) {
        const double next_lo[3] = {plate_thickness_m, -hw, 0.0};
        const double next_hi[3] = {plate_thickness_m + next_length_m, hw, height_m};
        hit = exit_inside(o, d, next_lo, next_hi, axis, positive);
      }
    }
  } else {
    hit = t_exit;
  }
  for (const auto& box : solids) hit = std::min(hit, enter_solid(o, d, box));
  return hit;
}

mission::CompartmentPrior TankScene::current_prior() const {
  return {to_world(Eigen::Vector3d(-0.5 * current_length_m, 0.0, 0.5 * height_m)),
          abs_rotated(world_from_wall.orientation, Eigen::Vector3d(current_length_m, width_m, height_m))};
}

mission::CompartmentPrior TankScene::next_prior() const {
  return {to_world(Eigen::Vector3d(plate_thickness_m + 0.5 * next_length_m, 0.0, 0.5 * height_m)),
          abs_rotated(world_from_wall.orientation, Eigen::Vector3d(next_length_m, width_m, height_m))};
}

Eigen::Vector3d TankScene::hole_centre_world(std::size_t i) const {
  return to_world(Eigen::Vector3d(0.0, holes.at(i).centre_y_m, holes.at(i).centre_z_m));
}

Eigen::Vector3d TankScene::normal_world() const { return world_from_wall.orientation * Eigen::Vector3d::UnitX(); }

void TankScene::add_stiffeners(double z0_m, double spacing_m, double depth_m, double clearance_m) {
  const double hw = 0.5 * width_m;
  for (double z = z0_m; z < height_m; z += spacing_m) {
    // Pieces of [−hw, hw] that stay `clearance_m` clear of every hole the stiffener would cross.
    std::vector<std::pair<double, double>> cuts;
    for (const auto& h : holes) {
      if (std::abs(z - h.centre_z_m) < 0.5 * h.height_m + clearance_m) {
        cuts.emplace_back(h.centre_y_m - 0.5 * h.width_m - clearance_m, h.centre_y_m + 0.5 * h.width_m + clearance_m);
      }
    }
    std::sort(cuts.begin(), cuts.end());
    double y = -hw;
    auto piece = [&](double y0, double y1) {
      if (y1 - y0 < 0.05) return;
      solids.push_back({Eigen::Vector3d(-depth_m, y0, z - 0.006), Eigen::Vector3d(0.0, y1, z + 0.006)});  // web
      solids.push_back(
          {Eigen::Vector3d(-depth_m - 0.012, y0, z - 0.05), Eigen::Vector3d(-depth_m, y1, z + 0.05)});  // flange
    };
    for (const auto& [c0, c1] : cuts) {
      piece(y, std::max(y, c0));
      y = std::max(y, c1);
    }
    piece(y, hw);
  }
}

void TankScene::block_hole_behind(std::size_t i, double gap_m, double overlap_m) {
  const RoundedHole& h = holes.at(i);
  const double x0 = plate_thickness_m + gap_m;
  solids.push_back(
      {Eigen::Vector3d(x0, h.centre_y_m - 0.5 * h.width_m - overlap_m, h.centre_z_m - 0.5 * h.height_m - overlap_m),
       Eigen::Vector3d(x0 + 0.01, h.centre_y_m + 0.5 * h.width_m + overlap_m,
                       h.centre_z_m + 0.5 * h.height_m + overlap_m)});
}

OusterModel OusterModel::load_rmf_os0_64() {
  const auto path = shared_data_dir() / "ouster" / "rmf_os0_64.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  const nlohmann::json j = nlohmann::json::parse(in);
  OusterModel m;
  m.altitude_deg = j.at("beam_altitude_angles").get<std::vector<double>>();
  m.azimuth_deg = j.at("beam_azimuth_angles").get<std::vector<double>>();
  m.pixel_shift_by_row = j.at("data_format").at("pixel_shift_by_row").get<std::vector<int>>();
  m.columns_per_frame = j.at("data_format").at("columns_per_frame").get<std::uint16_t>();
  m.lidar_origin_to_beam_origin_mm = j.at("lidar_origin_to_beam_origin_mm").get<double>();
  const auto t = j.at("lidar_to_sensor_transform").get<std::vector<double>>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m.lidar_to_sensor(r, c) = t.at(static_cast<std::size_t>(4 * r + c));
  }
  return m;
}

mission::OusterBeamIntrinsics OusterModel::intrinsics(std::uint16_t columns) const {
  return {altitude_deg, azimuth_deg, columns, lidar_origin_to_beam_origin_mm, lidar_to_sensor};
}

mission::LidarRayTable OusterModel::ray_table(std::uint16_t columns) const {
  auto table = mission::LidarRayTable::from_ouster(intrinsics(columns));
  if (!table.ok()) throw std::runtime_error(table.error().message);
  return std::move(table).value();
}

void render_scan(const TankScene& scene, const OusterModel& model, const Pose& world_from_sensor,
                 const RenderOptions& options, LidarScan& scan) {
  const auto rings = static_cast<std::uint16_t>(model.altitude_deg.size());
  const std::uint16_t columns = options.columns;
  if (scan.rings != rings || scan.columns != columns) scan.reset(rings, columns);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.range_noise_sigma_m);
  const Eigen::Matrix3d r_ls = model.lidar_to_sensor.topLeftCorner<3, 3>();
  const Eigen::Vector3d t_ls = model.lidar_to_sensor.topRightCorner<3, 1>() * 1e-3;
  // Lidar frame → wall frame, once per scan, as plain numbers.
  const Pose wall_from_sensor = scene.world_from_wall.inverse().compose(world_from_sensor);
  const Eigen::Matrix3d r_wl_m = wall_from_sensor.orientation.toRotationMatrix() * r_ls;
  const Eigen::Vector3d t_wl_v = wall_from_sensor.transform(t_ls);
  double r_wl[9];
  double t_wl[3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r_wl[3 * i + j] = r_wl_m(i, j);
    t_wl[i] = t_wl_v[i];
  }
  const double n_m = model.lidar_origin_to_beam_origin_mm * 1e-3;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  double r_ls_a[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r_ls_a[3 * i + j] = r_ls(i, j);
  }
  // θe per column and φ, θa per ring (DESIGN §4), as sines and cosines.
  std::vector<double> cos_e(columns), sin_e(columns);
  for (std::uint16_t c = 0; c < columns; ++c) {
    const double encoder = 90112.0 * c / columns;
    const double theta_e = kTwoPi * (1.0 - encoder / 90112.0);
    cos_e[c] = std::cos(theta_e);
    sin_e[c] = std::sin(theta_e);
  }
  for (std::uint16_t r = 0; r < rings; ++r) {
    const double phi = kTwoPi * model.altitude_deg[r] / 360.0;
    const double theta_a = -kTwoPi * model.azimuth_deg[r] / 360.0;
    const double cos_phi = std::cos(phi), sin_phi = std::sin(phi);
    const double cos_a = std::cos(theta_a), sin_a = std::sin(theta_a);
    for (std::uint16_t c = 0; c < columns; ++c) {
      // cos/sin(θe + θa) by the addition theorems.
      const double cos_ea = cos_e[c] * cos_a - sin_e[c] * sin_a;
      const double sin_ea = sin_e[c] * cos_a + cos_e[c] * sin_a;
      const double d_l[3] = {cos_ea * cos_phi, sin_ea * cos_phi, sin_phi};
      const double o_l[3] = {n_m * cos_e[c], n_m * sin_e[c], 0.0};
      double o_wall[3], d_wall[3];
      for (int k = 0; k < 3; ++k) {
        o_wall[k] = r_wl[3 * k] * o_l[0] + r_wl[3 * k + 1] * o_l[1] + r_wl[3 * k + 2] * o_l[2] + t_wl[k];
        d_wall[k] = r_wl[3 * k] * d_l[0] + r_wl[3 * k + 1] * d_l[1] + r_wl[3 * k + 2] * d_l[2];
      }
      const double t = scene.cast_wall(o_wall, d_wall);
      const std::size_t i = scan.index(r, c);
      const double range_m = t + n_m;
      if (!std::isfinite(t) || range_m < options.min_range_m || range_m > options.max_range_m) {
        scan.range_mm[i] = 0;
        scan.points_sensor[i] = Eigen::Vector3f::Constant(nan);
        continue;
      }
      const double noisy_m = range_m + noise(rng);
      const auto range_mm = static_cast<std::uint32_t>(std::lround(std::max(noisy_m, n_m) * 1000.0));
      scan.range_mm[i] = range_mm;
      const double along = range_mm * 1e-3 - n_m;
      const double p_l[3] = {along * d_l[0] + o_l[0], along * d_l[1] + o_l[1], along * d_l[2] + o_l[2]};
      float p_s[3];
      for (int k = 0; k < 3; ++k) {
        p_s[k] = static_cast<float>(r_ls_a[3 * k] * p_l[0] + r_ls_a[3 * k + 1] * p_l[1] + r_ls_a[3 * k + 2] * p_l[2] +
                                    t_ls[k]);
      }
      scan.points_sensor[i] = Eigen::Vector3f(p_s[0], p_s[1], p_s[2]);
    }
  }
  for (std::uint16_t c = 0; c < columns; ++c) {
    scan.column_valid[c] = 1;
    scan.column_stamp_ns[c] = 0;
  }
  scan.missing_columns = 0;
}

Pose sensor_pose_facing_wall(const TankScene& scene, double distance_m, double lateral_m, double z_m, double yaw_deg,
                             double pitch_deg, double roll_deg) {
  const double deg = std::numbers::pi / 180.0;
  const Eigen::Quaterniond wall_from_sensor = Eigen::AngleAxisd(yaw_deg * deg, Eigen::Vector3d::UnitZ()) *
                                              Eigen::AngleAxisd(pitch_deg * deg, Eigen::Vector3d::UnitY()) *
                                              Eigen::AngleAxisd(roll_deg * deg, Eigen::Vector3d::UnitX());
  return scene.world_from_wall.compose(Pose{Eigen::Vector3d(-distance_m, lateral_m, z_m), wall_from_sensor});
}

}  // namespace ballast::test
