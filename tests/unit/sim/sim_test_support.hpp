#pragma once
// Small scenarios written in the tests, so each test states the world it relies on.
#include <string>

#include <gtest/gtest.h>

#include "sim/scenario.hpp"
#include "support/paths.hpp"

namespace ballast::sim::test {

inline std::string metadata_path() {
  return (ballast::test::shared_data_dir() / "ouster" / "rmf_os0_64.json").string();
}

/// The sensors/vehicle block shared by the test scenarios: no noise unless a test asks for it.
inline std::string quiet_models(const std::string& lidar_extra = "") {
  const bool noise_given = lidar_extra.find("range_noise_sigma_m") != std::string::npos;
  return "sensors:\n  lidar: {metadata: " + metadata_path() + (noise_given ? "" : ", range_noise_sigma_m: 0") +
         lidar_extra + "}\nvehicle: {disturbance_accel_sigma_mps2: 0}\n";
}

/// One empty 4 × 3 × 3 m compartment (interior from the origin), robot in the middle.
inline std::string empty_box_yaml(const std::string& extra = "", const std::string& lidar_extra = "") {
  return "name: box\nseed: 7\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5], size_m: [4, 3, 3]}\n"
         "mission:\n  start_position_m: [2, 1.5, 1.5]\n  delta_max_m: 1.25\n" +
         quiet_models(lidar_extra) + extra;
}

/// Two 3 × 3 × 3 m compartments side by side along x, joined by a 0.8 × 0.6 m manhole.
inline std::string two_rooms_yaml(const std::string& extra = "") {
  return "name: two\nseed: 3\ncompartments:\n  grid: {rows: 1, cols: 2, length_m: 3, width_m: 3, height_m: 3, "
         "plate_thickness_m: 0.02}\n"
         "openings:\n  - {between: [K1, K2], type: manhole, width_m: 0.8, height_m: 0.6, sill_m: 0.6, "
         "corner_radius_m: 0.1}\n"
         "mission:\n  start_position_m: [1.5, 1.5, 1.0]\n  delta_max_m: 1.25\n" +
         quiet_models() + extra;
}

inline Scenario parse_or_die(const std::string& text) {
  auto s = parse_scenario(text, "test.yaml");
  if (!s.ok()) {
    ADD_FAILURE() << s.error().message;
    return {};
  }
  return std::move(s).value();
}

}  // namespace ballast::sim::test
