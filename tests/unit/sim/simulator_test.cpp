#include "sim/simulator.hpp"

#include <filesystem>

#include <gtest/gtest.h>

#include "sim/rng.hpp"
#include "sim_test_support.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::sim {
namespace {

SimulatorOptions fast_options() {
  SimulatorOptions o;
  o.inspectable = false;
  o.cache_dir.clear();
  return o;
}

// Two rooms with structure, a 512-column LiDAR and noise on everything: the determinism fixture.
std::string noisy_two_rooms(std::uint64_t seed) {
  std::string text = test::two_rooms_yaml(
      "structure:\n  longitudinals: {spacing_m: 0.7}\n  web_frames: {spacing_m: 1.5}\n  anodes: {per_compartment: "
      "2}\n");
  text.replace(text.find("seed: 3"), 7, "seed: " + std::to_string(seed));
  text.replace(text.find("range_noise_sigma_m: 0"), 22, "range_noise_sigma_m: 0.01, columns: 512");
  text.replace(text.find("disturbance_accel_sigma_mps2: 0"), 31, "disturbance_accel_sigma_mps2: 0.1");
  return text;
}

// Hashes every byte the simulator hands out, in the order it hands them out.
struct OutputHash {
  Fnv1a64 h;
  std::size_t scans = 0, imu = 0, frames = 0, odometry = 0, battery = 0;
  SimulatorSinks sinks() {
    SimulatorSinks s;
    s.lidar = [this](const LidarScan& scan) {
      ++scans;
      h.add_value(scan.stamp_ns);
      h.add_value(scan.frame_id);
      h.add(scan.range_mm.data(), scan.range_mm.size() * sizeof(std::uint32_t));
      h.add(scan.points_sensor.data(), scan.points_sensor.size() * sizeof(Eigen::Vector3f));
      h.add(scan.column_stamp_ns.data(), scan.column_stamp_ns.size() * sizeof(TimeNs));
    };
    s.imu = [this](const ImuSample& m) {
      ++imu;
      h.add_value(m.stamp_ns);
      h.add(m.accel_flu_mps2.data(), 3 * sizeof(double));
      h.add(m.gyro_flu_radps.data(), 3 * sizeof(double));
    };
    s.camera = [this](const CameraFrame& f) {
      ++frames;
      h.add_value(f.stamp_ns);
      h.add(f.world_camera.position.data(), 3 * sizeof(double));
      h.add_value(f.samples_seen);
    };
    s.odometry = [this](const OdometrySample& o) {
      ++odometry;
      h.add_value(o.stamp_ns);
      h.add(o.pose.position.data(), 3 * sizeof(double));
      h.add(o.pose.orientation.coeffs().data(), 4 * sizeof(double));
    };
    s.battery = [this](const BatteryState& b) {
      ++battery;
      h.add_value(b.remaining_fraction);
    };
    return s;
  }
};

std::uint64_t fly_and_hash(std::uint64_t seed, OutputHash* counts = nullptr) {
  const Scenario s = test::parse_or_die(noisy_two_rooms(seed));
  auto sim = Simulator::create(s, fast_options());
  EXPECT_TRUE(sim.ok());
  OutputHash out;
  (*sim)->set_sinks(out.sinks());
  // Towards the manhole and through it, with setpoints changing at 20 Hz like the guidance task.
  for (int k = 1; k <= 40; ++k) {
    Setpoint sp;
    sp.position_enu_m = {1.5 + 0.05 * k, 1.5, 0.9};
    sp.yaw_rad = 0.01 * k;
    (*sim)->set_setpoint(sp);
    (*sim)->step_to(k * 50 * kNsPerMs);
  }
  out.h.add_value((*sim)->state().pose.position.x());
  if (counts != nullptr) *counts = out;
  return out.h.value();
}

TEST(Simulator, SameScenarioAndSeedGiveTheSameBytes) {
  OutputHash counts;
  const std::uint64_t a = fly_and_hash(5, &counts);
  const std::uint64_t b = fly_and_hash(5);
  const std::uint64_t c = fly_and_hash(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c) << "the seed must drive the noise";
  // 2 s: 20 sweeps at 10 Hz; 800 IMU samples (the first at 2.5 ms); camera, odometry and battery
  // start at t = 0 and include t = 2 s.
  EXPECT_EQ(counts.scans, 20U);
  EXPECT_EQ(counts.imu, 800U);
  EXPECT_EQ(counts.frames, 21U);
  EXPECT_EQ(counts.odometry, 101U);
  EXPECT_EQ(counts.battery, 21U);
}

TEST(Simulator, OutputsComeInTimeOrderAtTheirRates) {
  const Scenario s = test::parse_or_die(test::empty_box_yaml());
  auto sim = Simulator::create(s, fast_options());
  ASSERT_TRUE(sim.ok());
  std::vector<TimeNs> stamps;
  std::vector<TimeNs> scan_stamps;
  SimulatorSinks sinks;
  sinks.imu = [&](const ImuSample& m) { stamps.push_back(m.stamp_ns); };
  sinks.camera = [&](const CameraFrame& f) { stamps.push_back(f.stamp_ns); };
  sinks.odometry = [&](const OdometrySample& o) { stamps.push_back(o.stamp_ns); };
  sinks.lidar = [&](const LidarScan& scan) {
    scan_stamps.push_back(scan.stamp_ns);
    EXPECT_TRUE(scan.complete());
    for (std::size_t c = 1; c < scan.columns; ++c) {
      ASSERT_EQ(scan.column_stamp_ns[c] - scan.column_stamp_ns[c - 1] >= 97'656 &&
                    scan.column_stamp_ns[c] - scan.column_stamp_ns[c - 1] <= 97'657,
                true);
    }
    EXPECT_EQ(scan.column_stamp_ns[0], scan.stamp_ns);
  };
  (*sim)->set_sinks(sinks);
  (*sim)->step_to(kNsPerS + 1);
  EXPECT_TRUE(std::is_sorted(stamps.begin(), stamps.end()));
  EXPECT_LE(stamps.back(), (*sim)->now_ns());
  ASSERT_EQ(scan_stamps.size(), 10U);  // the 10th sweep's last column is at 1 s - 1/10240 s
  for (std::size_t k = 0; k < scan_stamps.size(); ++k)
    EXPECT_EQ(scan_stamps[k], static_cast<TimeNs>(k) * 100 * kNsPerMs);
  EXPECT_EQ((*sim)->now_ns(), kNsPerS);  // whole physics steps only
  (*sim)->step_to(kNsPerS / 2);          // the past: nothing happens
  EXPECT_EQ((*sim)->now_ns(), kNsPerS);
}

TEST(Simulator, LidarColumnsUseThePoseAtTheirOwnTime) {
  std::string text = test::empty_box_yaml();
  text.replace(text.find("start_position_m: [2, 1.5, 1.5]"), 31, "start_position_m: [0.6, 1.5, 1.5]");
  const Scenario s = test::parse_or_die(text);
  auto sim = Simulator::create(s, fast_options());
  ASSERT_TRUE(sim.ok());
  // Fly east at ~1 m/s; record the true pose at every physics step.
  std::vector<std::pair<TimeNs, Pose>> poses;
  const LidarScan* last = nullptr;
  LidarScan copy;
  SimulatorSinks sinks;
  sinks.lidar = [&](const LidarScan& scan) {
    copy = scan;
    last = &copy;
  };
  (*sim)->set_sinks(sinks);
  Setpoint sp;
  sp.mode = Setpoint::Mode::kVelocity;
  sp.velocity_enu_mps = {1.0, 0.0, 0.0};
  (*sim)->set_setpoint(sp);
  (*sim)->step_to(1'500 * kNsPerMs);  // up to speed
  poses.emplace_back((*sim)->now_ns(), (*sim)->state().pose);
  while ((*sim)->now_ns() < 1'800 * kNsPerMs) {
    (*sim)->step_to((*sim)->now_ns() + (*sim)->physics_step_ns());
    poses.emplace_back((*sim)->now_ns(), (*sim)->state().pose);
  }
  ASSERT_NE(last, nullptr);
  ASSERT_GE(last->stamp_ns, poses.front().first);
  auto pose_at = [&](TimeNs t) {
    for (std::size_t k = 1; k < poses.size(); ++k) {
      if (poses[k].first >= t) {
        const double a =
            static_cast<double>(t - poses[k - 1].first) / static_cast<double>(poses[k].first - poses[k - 1].first);
        Pose p;
        p.position = poses[k - 1].second.position + a * (poses[k].second.position - poses[k - 1].second.position);
        p.orientation = poses[k - 1].second.orientation.slerp(a, poses[k].second.orientation);
        return p;
      }
    }
    return poses.back().second;
  };
  const Pose mount = (*sim)->lidar().body_to_sensor();
  auto off_the_walls = [&](const Pose& world_sensor, const Eigen::Vector3f& p) {
    const Eigen::Vector3d w = world_sensor.transform(p.cast<double>());
    const Eigen::Vector3d lo = w;
    const Eigen::Vector3d hi = Eigen::Vector3d(4, 3, 3) - w;
    return std::min(lo.cwiseAbs().minCoeff(), hi.cwiseAbs().minCoeff());
  };
  double worst_own = 0;
  double worst_frame_start = 0;
  const Pose at_start = pose_at(last->stamp_ns).compose(mount);
  for (std::size_t c = 0; c < last->columns; ++c) {
    const Pose own = pose_at(last->column_stamp_ns[c]).compose(mount);
    for (std::size_t r = 0; r < last->rings; ++r) {
      const std::size_t i = last->index(r, c);
      if (last->range_mm[i] == 0) continue;
      worst_own = std::max(worst_own, off_the_walls(own, last->points_sensor[i]));
      worst_frame_start = std::max(worst_frame_start, off_the_walls(at_start, last->points_sensor[i]));
    }
  }
  EXPECT_LT(worst_own, 0.005);         // each column was taken from where the robot was then
  EXPECT_GT(worst_frame_start, 0.05);  // one pose for the whole sweep would smear by v·T ≈ 0.1 m
}

TEST(Simulator, SteppingDoesNotAllocate) {
  const Scenario s = test::parse_or_die(noisy_two_rooms(2));
  auto sim = Simulator::create(s, fast_options());
  ASSERT_TRUE(sim.ok());
  std::size_t scans = 0;
  double sum = 0;
  SimulatorSinks sinks;
  sinks.lidar = [&](const LidarScan& scan) { scans += scan.complete() ? 1 : 0; };
  sinks.imu = [&](const ImuSample& m) { sum += m.accel_flu_mps2.z(); };
  sinks.camera = [&](const CameraFrame& f) { sum += static_cast<double>(f.samples_seen); };
  (*sim)->set_sinks(sinks);
  (*sim)->step_to(200 * kNsPerMs);  // warm-up
  ballast::test::AllocationWindow window;
  for (int k = 1; k <= 20; ++k) {
    Setpoint sp;
    sp.position_enu_m = {1.5 + 0.05 * k, 1.5, 1.0};
    (*sim)->set_setpoint(sp);
    (*sim)->step_to(200 * kNsPerMs + k * 50 * kNsPerMs);
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GE(scans, 10U);
  EXPECT_GT(sum, 0.0);
}

TEST(Simulator, StartsNoThreads) {
  auto threads = [] {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/task")) ++n;
    return n;
  };
  const std::size_t before = threads();
  const Scenario s = test::parse_or_die(noisy_two_rooms(1));
  auto sim = Simulator::create(s, fast_options());
  ASSERT_TRUE(sim.ok());
  (*sim)->step_to(300 * kNsPerMs);
  EXPECT_EQ(threads(), before);
}

TEST(Simulator, CameraCoverageSeesWhatIsInFrontWithinDeltaMax) {
  std::string text = test::empty_box_yaml();
  // Facing the east wall (x = 4) from 1 m: the camera (0.12 m ahead of the body) is 0.88 m away.
  text.replace(text.find("start_position_m: [2, 1.5, 1.5]"), 31, "start_position_m: [3.0, 1.5, 1.5]");
  const Scenario s = test::parse_or_die(text);
  auto sim = Simulator::create(s, fast_options());
  ASSERT_TRUE(sim.ok());
  (*sim)->step_to(150 * kNsPerMs);  // two camera frames
  const auto& samples = (*sim)->samples().samples();
  const auto& distance = (*sim)->seen_distance_m();
  const Eigen::Vector3d camera = (*sim)->state().pose.transform((*sim)->camera().body_to_camera.position);
  std::size_t seen = 0;
  std::size_t seen_on_east_wall = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!std::isfinite(distance[i])) continue;
    ++seen;
    const Eigen::Vector3d p = samples[i].position_m.cast<double>();
    EXPECT_LE(distance[i], 1.25f);
    EXPECT_LE((p - camera).norm(), 1.25 + 0.01);
    EXPECT_GT(p.x(), camera.x()) << "nothing behind the camera";
    seen_on_east_wall += std::abs(p.x() - 4.0) < 1e-6 ? 1 : 0;
  }
  EXPECT_GT(seen_on_east_wall, 100U);  // a disc of radius ~0.9 m at 100 samples/m²
  const CoverageReport report = (*sim)->coverage();
  EXPECT_NEAR(report.by_label[0].seen_m2, static_cast<double>(seen) / 100.0, 0.05 * static_cast<double>(seen) / 100.0);
}

}  // namespace
}  // namespace ballast::sim
