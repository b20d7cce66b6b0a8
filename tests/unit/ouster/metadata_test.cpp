#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_metadata.hpp"
#include "support/paths.hpp"

namespace ballast::drivers::ouster {
namespace {

std::filesystem::path data(const char* name) { return test::shared_data_dir() / "ouster" / name; }

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OusterMetadata, ReadsTheTrialOs0_64Unit) {
  auto info = load_metadata(data("rmf_os0_64.json"));
  ASSERT_TRUE(info.ok()) << info.error().message;
  EXPECT_EQ(info->product_line, "OS-0-64-U13");
  EXPECT_EQ(info->beams, 64);
  EXPECT_EQ(info->columns_per_frame, 512);
  EXPECT_EQ(info->columns_per_packet, 16);
  EXPECT_EQ(info->frequency_hz, 10);
  EXPECT_EQ(info->profile, LidarProfile::kLegacy);
  EXPECT_EQ(info->column_window_first, 0);
  EXPECT_EQ(info->column_window_last, 511);
  EXPECT_EQ(info->columns_in_window(), 512);
  EXPECT_EQ(info->udp_port_lidar, 35198);
  EXPECT_EQ(info->udp_port_imu, 45943);
  EXPECT_EQ(info->initialization_id, 8247301U);
  ASSERT_EQ(info->beam_altitude_deg.size(), 64U);
  EXPECT_DOUBLE_EQ(info->beam_altitude_deg.front(), 45.85);
  EXPECT_DOUBLE_EQ(info->beam_altitude_deg.back(), -45.46);
  EXPECT_DOUBLE_EQ(info->beam_azimuth_deg[1], -3.32);
  ASSERT_EQ(info->pixel_shift_by_row.size(), 64U);
  EXPECT_EQ(info->pixel_shift_by_row[0], 16);
  EXPECT_EQ(info->pixel_shift_by_row[1], -5);
  EXPECT_DOUBLE_EQ(info->lidar_origin_to_beam_origin_mm, 27.67);
  EXPECT_DOUBLE_EQ(info->lidar_to_sensor[0], -1.0);
  EXPECT_DOUBLE_EQ(info->lidar_to_sensor[5], -1.0);
  EXPECT_DOUBLE_EQ(info->lidar_to_sensor[11], 36.18);
  EXPECT_DOUBLE_EQ(info->imu_to_sensor[3], 6.253);
}

TEST(OusterMetadata, OlderFlatLayoutWithoutProfileIsLegacyOnDefaultPorts) {
  auto info = load_metadata(data("OS-1-32-G_v2.1.1_1024x10.json"));
  ASSERT_TRUE(info.ok()) << info.error().message;
  EXPECT_EQ(info->beams, 32);
  EXPECT_EQ(info->columns_per_frame, 1024);
  EXPECT_EQ(info->profile, LidarProfile::kLegacy);
  EXPECT_EQ(info->udp_port_lidar, 7502);
  EXPECT_EQ(info->udp_port_imu, 7503);
  EXPECT_EQ(info->initialization_id, 0U);
}

TEST(OusterMetadata, ReadsRng19ProfileOf128BeamUnit) {
  auto info = load_metadata(data("OS-2-128-U1_v2.3.0_1024x10.json"));
  ASSERT_TRUE(info.ok()) << info.error().message;
  EXPECT_EQ(info->beams, 128);
  EXPECT_EQ(info->profile, LidarProfile::kRng19Rfl8Sig16Nir16);
  EXPECT_EQ(info->initialization_id, 5431293U);
  EXPECT_DOUBLE_EQ(info->lidar_to_sensor[11], 78.296);
}

TEST(OusterMetadata, NestedLayoutGivesTheSameSensor) {
  // Rebuild the trial unit's metadata in the firmware ≥ 2.4 nested layout and compare.
  const auto flat = nlohmann::json::parse(read_text(data("rmf_os0_64.json")));
  nlohmann::json nested;
  nested["beam_intrinsics"] = {{"beam_altitude_angles", flat["beam_altitude_angles"]},
                               {"beam_azimuth_angles", flat["beam_azimuth_angles"]},
                               {"lidar_origin_to_beam_origin_mm", flat["lidar_origin_to_beam_origin_mm"]}};
  nested["lidar_data_format"] = flat["data_format"];
  nested["config_params"] = {{"lidar_mode", "512x10"}, {"udp_port_lidar", 7502}, {"udp_port_imu", 7503}};
  nested["lidar_intrinsics"] = {{"lidar_to_sensor_transform", flat["lidar_to_sensor_transform"]}};
  nested["imu_intrinsics"] = {{"imu_to_sensor_transform", flat["imu_to_sensor_transform"]}};
  nested["sensor_info"] = {{"prod_line", "OS-0-64-U13"}, {"initialization_id", 8247301}};
  auto a = load_metadata(data("rmf_os0_64.json"));
  auto b = parse_metadata(nested.dump(), "nested.json");
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(a->beam_altitude_deg, b->beam_altitude_deg);
  EXPECT_EQ(a->beam_azimuth_deg, b->beam_azimuth_deg);
  EXPECT_EQ(a->pixel_shift_by_row, b->pixel_shift_by_row);
  EXPECT_EQ(a->lidar_to_sensor, b->lidar_to_sensor);
  EXPECT_EQ(a->columns_per_frame, b->columns_per_frame);
  EXPECT_EQ(b->udp_port_lidar, 7502);
  EXPECT_EQ(b->product_line, "OS-0-64-U13");
}

class BrokenMetadata : public ::testing::Test {
 protected:
  nlohmann::json good = nlohmann::json::parse(read_text(data("rmf_os0_64.json")));
  std::string error_for(const nlohmann::json& doc) {
    auto r = parse_metadata(doc.dump(), "m.json");
    return r.ok() ? std::string("(accepted)") : r.error().message;
  }
};

TEST_F(BrokenMetadata, RejectsTextThatIsNotJson) {
  auto r = parse_metadata("{\"beam_altitude_angles\": [1, 2", "m.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "m.json: not valid JSON");
}

TEST_F(BrokenMetadata, NamesMissingPixelsPerColumn) {
  good["data_format"].erase("pixels_per_column");
  EXPECT_EQ(error_for(good), "m.json: data_format.pixels_per_column: missing");
}

TEST_F(BrokenMetadata, RejectsShiftTableOfWrongLength) {
  good["data_format"]["pixel_shift_by_row"].erase(0);
  EXPECT_EQ(error_for(good), "m.json: data_format.pixel_shift_by_row: 63 entries but pixels_per_column is 64");
}

TEST_F(BrokenMetadata, RejectsUnsupportedProfile) {
  good["data_format"]["udp_profile_lidar"] = "RNG15_RFL8_NIR8";
  EXPECT_NE(error_for(good).find("profile 'RNG15_RFL8_NIR8' is not supported"), std::string::npos);
}

TEST_F(BrokenMetadata, RejectsNonNumericAngle) {
  good["beam_altitude_angles"][3] = "high";
  EXPECT_EQ(error_for(good), "m.json: beam_altitude_angles[3]: expected a number, found string");
}

TEST_F(BrokenMetadata, RejectsTransformWithTwelveEntries) {
  good["lidar_to_sensor_transform"].erase(15);
  good["lidar_to_sensor_transform"].erase(14);
  good["lidar_to_sensor_transform"].erase(13);
  good["lidar_to_sensor_transform"].erase(12);
  EXPECT_EQ(error_for(good), "m.json: lidar_to_sensor_transform: expected 16 numbers (row-major 4x4), found 12");
}

TEST_F(BrokenMetadata, RejectsLidarModeDisagreeingWithColumns) {
  good["lidar_mode"] = "1024x10";
  EXPECT_NE(error_for(good).find("lidar_mode: '1024x10' does not match columns_per_frame 512"), std::string::npos);
}

TEST_F(BrokenMetadata, RejectsBeamCountOutsideSixteenTo128) {
  good["data_format"]["pixels_per_column"] = 256;
  EXPECT_EQ(error_for(good), "m.json: data_format.pixels_per_column: expected an integer in [16, 128], found 256.0");
}

TEST(OusterMetadata, ColumnWindowMayWrapThroughZero) {
  SensorInfo info;
  info.columns_per_frame = 512;
  info.column_window_first = 500;
  info.column_window_last = 11;
  EXPECT_EQ(info.columns_in_window(), 24);
  EXPECT_TRUE(info.in_window(505));
  EXPECT_TRUE(info.in_window(0));
  EXPECT_TRUE(info.in_window(11));
  EXPECT_FALSE(info.in_window(12));
  EXPECT_FALSE(info.in_window(499));
  EXPECT_FALSE(info.in_window(512));
}

TEST(OusterMetadata, ReportsMissingFile) {
  auto r = load_metadata("/nonexistent/sensor.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "/nonexistent/sensor.json: cannot open");
}

}  // namespace
}  // namespace ballast::drivers::ouster
