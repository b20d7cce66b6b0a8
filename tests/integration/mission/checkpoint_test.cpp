// The mission checkpoint (docs/mission.md "Resume"): what a resumed mission reads back is what was written —
// the compartments' states, the known manholes with their through paths and measured flight times, the map —
// and a damaged state file is refused with the file and the field named.
#include "autonomy/checkpoint.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "support/checkpoint_example.hpp"
#include "support/paths.hpp"

namespace ballast::autonomy {
namespace {

map::MapConfig small_map() { return test::checkpoint_map_config(); }
Checkpoint example() { return test::checkpoint_example(); }

/// example() written to `dir` (with an empty map): its state.json, for a test to spoil.
std::filesystem::path written_state(const test::TempDir& dir) {
  auto m = map::VoxelMap::create(small_map());
  EXPECT_TRUE(m.ok());
  EXPECT_TRUE(m.ok() && write_checkpoint(dir.path(), example(), *m, {}).ok());
  return dir.path() / "checkpoint" / "state.json";
}

nlohmann::json read_json(const std::filesystem::path& file) {
  nlohmann::json j;
  std::ifstream in(file);
  in >> j;
  return j;
}

TEST(MissionCheckpoint, WhatIsReadBackIsWhatWasWritten) {
  const test::TempDir dir("ballast-checkpoint");
  auto m = map::VoxelMap::create(small_map());
  ASSERT_TRUE(m.ok()) << m.error().message;
  m->set_log_odds(7, 2.0f);  // one known voxel, seen from 0.8 m through its +y face
  m->mark_seen(7, 0.8);
  m->mark_face_seen(7, 3);
  const std::vector<float> seen = {0.5f, 1.2f, 3.0f};
  Checkpoint c = example();
  c.gvi_passes = 2;
  c.map_hold_after_returns = 5;
  ASSERT_TRUE(write_checkpoint(dir.path(), c, *m, seen).ok());

  auto back_map = map::VoxelMap::create(small_map());
  std::vector<float> back_seen;
  auto r = read_checkpoint(dir.path(), &*back_map, &back_seen);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->scenario, c.scenario);
  EXPECT_EQ(r->seed, c.seed);
  EXPECT_EQ(r->sortie, c.sortie);
  EXPECT_EQ(r->gvi_passes, 2U);  // what a resumed run flies with
  EXPECT_EQ(r->map_hold_after_returns, 5U);
  EXPECT_DOUBLE_EQ(r->mission_time_s, c.mission_time_s);
  EXPECT_EQ(r->digest, c.digest);
  EXPECT_EQ(r->states, c.states);
  EXPECT_EQ(r->manholes_traversed, c.manholes_traversed);
  EXPECT_EQ(r->compartment_seconds, c.compartment_seconds);
  EXPECT_EQ(back_seen, seen);
  EXPECT_EQ(back_map->occupancy(7), map::Occupancy::kOccupied);
  EXPECT_EQ(back_map->view_distance_mm(7), 800U);
  EXPECT_EQ(back_map->seen_faces(7), 1U << 3);  // λ_C counts through the face marks (map/metrics.hpp)
  ASSERT_EQ(r->passages.size(), 2U);
  const Passage& p = r->passages[0];
  EXPECT_EQ(p.from, 0U);
  EXPECT_EQ(p.to, 2U);
  EXPECT_FALSE(p.open);
  EXPECT_DOUBLE_EQ(p.flown_s, 8.7);
  EXPECT_DOUBLE_EQ(p.opening.width_m, 0.59);
  EXPECT_LT((p.opening.centre_enu - c.passages[0].opening.centre_enu).norm(), 1e-12);
  ASSERT_EQ(p.through.size(), 2U);
  EXPECT_LT((p.through[1].position_enu - c.passages[0].through[1].position_enu).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(p.through[1].speed_mps, 0.3);
  EXPECT_TRUE(r->passages[1].open);
  EXPECT_DOUBLE_EQ(r->passages[1].flown_s, 0.0);
  EXPECT_EQ(r->walls_without_manhole, c.walls_without_manhole);
  EXPECT_EQ(r->gvi_flights, c.gvi_flights);
  EXPECT_DOUBLE_EQ(r->gvi_predicted_s_per_m2, 1.87);
  ASSERT_EQ(r->gvi_remainders.size(), 4U);
  EXPECT_TRUE(r->gvi_remainders[0].empty());
  ASSERT_EQ(r->gvi_remainders[1].size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const mission::Waypoint& w = r->gvi_remainders[1][i];
    const mission::Waypoint& e = c.gvi_remainders[1][i];
    EXPECT_LT((w.position_enu_m - e.position_enu_m).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(w.yaw_rad, e.yaw_rad);
    EXPECT_EQ(w.yaw_mode, e.yaw_mode);
    EXPECT_DOUBLE_EQ(w.max_speed_mps, e.max_speed_mps);
    EXPECT_EQ(w.stop, e.stop);
    EXPECT_DOUBLE_EQ(w.dwell_s, e.dwell_s);
    EXPECT_DOUBLE_EQ(w.blend_tolerance_m, e.blend_tolerance_m);
  }
}

TEST(MissionCheckpoint, AMapWrittenBeforeTheFaceMarksIsReadWithoutThem) {
  // Format 1 (before session 16): the same records without the face byte.
  const test::TempDir dir("ballast-checkpoint-v1");
  auto m = map::VoxelMap::create(small_map());
  ASSERT_TRUE(m.ok()) << m.error().message;
  m->set_log_odds(7, 2.0f);
  m->mark_seen(7, 0.8);
  m->mark_face_seen(7, 3);
  ASSERT_TRUE(write_checkpoint(dir.path(), example(), *m, {}).ok());
  const std::filesystem::path file = dir.path() / "checkpoint" / "map.bin";
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.resize(std::filesystem::file_size(file));
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  ASSERT_EQ(bytes.size(), 48U + 13U);  // header, one record of index, log-odds, distance, returns, faces
  ASSERT_EQ(bytes[7], '2');
  bytes[7] = '1';
  bytes.pop_back();
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  auto back = map::VoxelMap::create(small_map());
  auto r = read_checkpoint(dir.path(), &*back, nullptr);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(back->occupancy(7), map::Occupancy::kOccupied);
  EXPECT_EQ(back->view_distance_mm(7), 800U);
  EXPECT_EQ(back->seen_faces(7), 0U);
}

TEST(MissionCheckpoint, ANegativeFlightTimeIsRefusedNamingTheFileAndField) {
  const test::TempDir dir("ballast-checkpoint-bad");
  const std::filesystem::path state = written_state(dir);
  nlohmann::json j = read_json(state);
  ASSERT_DOUBLE_EQ(j.at("passages").at(0).at("flown_s").get<double>(), 8.7);
  j["passages"][0]["flown_s"] = -1.0;
  std::ofstream(state) << j.dump(1);
  auto r = read_checkpoint(dir.path(), nullptr, nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("state.json"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("flown_s"), std::string::npos) << r.error().message;
}

TEST(MissionCheckpoint, AWallOfACompartmentNotInTheTankIsRefusedAndAnOldCheckpointHasNone) {
  const test::TempDir dir("ballast-checkpoint-walls");
  const std::filesystem::path state = written_state(dir);
  nlohmann::json j = read_json(state);
  ASSERT_EQ(j.at("walls_without_manhole").size(), 2U);
  j["walls_without_manhole"][1] = {3, 4};  // four compartments: index 4 is not one of them
  std::ofstream(state) << j.dump(1);
  auto bad = read_checkpoint(dir.path(), nullptr, nullptr);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("walls_without_manhole"), std::string::npos) << bad.error().message;
  j.erase("walls_without_manhole");  // written before 2026-12-22
  j.erase("gvi_passes");             // ... and these before session 19: the defaults they were flown with
  j.erase("map_hold_after_returns");
  j.erase("gvi_flights");  // ... and these before session 22: no flight flown, none cut
  j.erase("gvi_remainders");
  j.erase("gvi_predicted_s_per_m2");  // ... and this before session 24: no flight flown whole yet
  std::ofstream(state) << j.dump(1);
  auto old = read_checkpoint(dir.path(), nullptr, nullptr);
  ASSERT_TRUE(old.ok()) << old.error().message;
  EXPECT_TRUE(old->walls_without_manhole.empty());
  EXPECT_EQ(old->gvi_flights, std::vector<std::uint32_t>(4, 0));
  ASSERT_EQ(old->gvi_remainders.size(), 4U);
  for (const mission::Path& rest : old->gvi_remainders) EXPECT_TRUE(rest.empty());
  EXPECT_TRUE(std::isnan(old->gvi_predicted_s_per_m2));
  EXPECT_EQ(old->gvi_passes, 1U);
  EXPECT_EQ(old->map_hold_after_returns, 0U);
}

TEST(MissionCheckpoint, NumbersTheMissionCannotResumeWithAreRefusedNamingTheField) {
  // Each spoils one field of a valid state file; the resolution would size the map, the others the clock, the
  // compartments' times and a manhole's through flight.
  const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> cases = {
      {[](nlohmann::json& j) { j["resolution_m"] = 0.0001; }, "resolution_m"},
      {[](nlohmann::json& j) { j["resolution_m"] = 2.0; }, "resolution_m"},
      {[](nlohmann::json& j) { j["sortie"] = 0; }, "sortie"},
      {[](nlohmann::json& j) { j["gvi_passes"] = 0; }, "gvi_passes"},
      {[](nlohmann::json& j) { j["gvi_passes"] = 9; }, "gvi_passes"},
      {[](nlohmann::json& j) { j["map_hold_after_returns"] = 70000; }, "map_hold_after_returns"},
      {[](nlohmann::json& j) { j["mission_time_s"] = -5.0; }, "mission_time_s"},
      {[](nlohmann::json& j) { j["compartment_seconds"].erase(0); }, "compartment_seconds"},
      {[](nlohmann::json& j) { j["compartment_seconds"][1] = -1.0; }, "compartment_seconds"},
      {[](nlohmann::json& j) {
         j["passages"][0]["normal"] = {0.0, 0.0, 0.0};
       },
       "passages[0]: normal"},
      {[](nlohmann::json& j) { j["passages"][0]["width_m"] = 0.0; }, "passages[0]: width_m"},
      {[](nlohmann::json& j) { j["passages"][0]["through"].erase(1); }, "passages[0]: through"},
      {[](nlohmann::json& j) { j["passages"][0]["through"][0][4] = -0.3; }, "passages[0]: through"},
      {[](nlohmann::json& j) { j["passages"][1]["to"] = 2; }, "passages[1]: from and to"},
      {[](nlohmann::json& j) { j["gvi_flights"].erase(3); }, "gvi_flights"},
      {[](nlohmann::json& j) { j["gvi_flights"][0] = -1; }, "gvi_flights"},
      {[](nlohmann::json& j) { j["gvi_flights"][0] = 4294967296ULL; }, "gvi_flights"},
      {[](nlohmann::json& j) { j["gvi_remainders"].erase(0); }, "gvi_remainders"},
      {[](nlohmann::json& j) { j["gvi_remainders"][1].erase(1); }, "gvi_remainders[1]"},
      {[](nlohmann::json& j) { j["gvi_remainders"][1][0][4] = 2; }, "gvi_remainders[1][0]"},
      {[](nlohmann::json& j) { j["gvi_remainders"][1][1][5] = -0.5; }, "gvi_remainders[1][1]"},
      {[](nlohmann::json& j) { j["gvi_remainders"][1][1].erase(8); }, "gvi_remainders[1][1]"},
      {[](nlohmann::json& j) { j["gvi_predicted_s_per_m2"] = 0.0; }, "gvi_predicted_s_per_m2"},
      {[](nlohmann::json& j) { j["gvi_predicted_s_per_m2"] = -1.5; }, "gvi_predicted_s_per_m2"},
      {[](nlohmann::json& j) { j["gvi_predicted_s_per_m2"] = "fast"; }, "gvi_predicted_s_per_m2"},
  };
  for (const auto& [spoil, field] : cases) {
    const test::TempDir dir("ballast-checkpoint-numbers");
    const std::filesystem::path state = written_state(dir);
    nlohmann::json j = read_json(state);
    spoil(j);
    std::ofstream(state) << j.dump(1);
    auto r = read_checkpoint(dir.path(), nullptr, nullptr);
    ASSERT_FALSE(r.ok()) << field;
    EXPECT_NE(r.error().message.find("state.json"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(field), std::string::npos) << r.error().message;
  }
}

TEST(MissionCheckpoint, ACorruptCountOrLogOddsInTheBinaryFilesIsRefusedBeforeItIsUsed) {
  const test::TempDir dir("ballast-checkpoint-binary");
  auto m = map::VoxelMap::create(small_map());
  ASSERT_TRUE(m.ok()) << m.error().message;
  m->set_log_odds(5, 1.0f);
  ASSERT_TRUE(write_checkpoint(dir.path(), example(), *m, {0.5f, 1.2f, 3.0f}).ok());
  const std::filesystem::path ck = dir.path() / "checkpoint";
  {
    // seen.bin announcing 2^31 distances and holding 3: refused, not a vector of 8 GiB.
    std::fstream f(ck / "seen.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8);
    const std::uint64_t n = 1ULL << 31;
    f.write(reinterpret_cast<const char*>(&n), sizeof n);
  }
  auto back = map::VoxelMap::create(small_map());
  std::vector<float> seen;
  auto r = read_checkpoint(dir.path(), &*back, &seen);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("seen.bin"), std::string::npos) << r.error().message;
  EXPECT_TRUE(seen.empty());
  ASSERT_TRUE(write_checkpoint(dir.path(), example(), *m, {0.5f, 1.2f, 3.0f}).ok());
  {
    // map.bin: the one voxel record's log-odds (after magic, resolution, lattice, count and its index) made NaN.
    std::fstream f(ck / "map.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8 + 8 + 6 * 4 + 8 + 4);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    f.write(reinterpret_cast<const char*>(&nan), sizeof nan);
  }
  auto r2 = read_checkpoint(dir.path(), &*back, &seen);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("map.bin"), std::string::npos) << r2.error().message;
}

}  // namespace
}  // namespace ballast::autonomy
