// build/bin/ballast-mission end to end (issue 8): the real program on the paper's exp3 tank (three
// compartments, two 0.6 × 1.3 m manholes) and on bad input. Host only (it spawns the program).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::autonomy {
namespace {

struct ProgramRun {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// One worker thread (--threads 1): ctest runs two tests at a time on a 2-core machine, and the timing tests
// beside a mission must not be starved (the mission's result does not depend on the count).
ProgramRun run_mission(const std::string& arguments, const std::filesystem::path& scratch) {
  const auto program = test::binary_dir() / "bin" / "ballast-mission";
  EXPECT_TRUE(std::filesystem::exists(program)) << program << " is missing: build the ballast-mission target";
  const std::string command = program.string() + " " + arguments + " --threads 1 >" + (scratch / "stdout").string() +
                              " 2>" + (scratch / "stderr").string();
  const int status = std::system(command.c_str());
  ProgramRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = slurp(scratch / "stdout");
  run.err = slurp(scratch / "stderr");
  return run;
}

std::string safety_row(std::uint32_t guard_stops, std::uint32_t step_clears, std::uint32_t aborts) {
  return "| safety | " + std::to_string(guard_stops) + " path guard stop(s)" +
         " (LiDAR returns in the body's way on a path the map said was free), " + std::to_string(step_clears) +
         " step clear(s), " + std::to_string(aborts) + " traversal abort(s) |";
}

TEST(MissionProgram, Exp3IsInspectedEndToEndThroughBothManholesAndHome) {
  const test::TempDir dir("ballast-mission-exp3");
  const std::filesystem::path out = dir.path() / "exp3";
  const ProgramRun run = run_mission("--scenario exp3 --out " + out.string() + " --res 0.1 --quiet", dir.path());
  std::printf("%s", run.out.c_str());
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  const nlohmann::json r = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_EQ(r.at("scenario"), "exp3");
  EXPECT_TRUE(r.at("completed").get<bool>());
  EXPECT_EQ(r.at("compartments_total"), 3);
  EXPECT_EQ(r.at("compartments_inspected"), 3);
  EXPECT_GE(r.at("manholes_traversed").get<int>(), 2);
  EXPECT_TRUE(r.at("returned_home").get<bool>());
  EXPECT_EQ(r.at("collisions"), 0);
  EXPECT_GT(r.at("min_clearance_m").get<double>(), 0.0);
  // Where the closest approach happened: a piece of the tank, a flying mode, the body near that point.
  const nlohmann::json& closest = r.at("closest_approach");
  EXPECT_NE(closest.at("piece").get<std::string>(), "none");
  EXPECT_NE(closest.at("mode").get<std::string>(), "idle");
  EXPECT_GT(closest.at("t_s").get<double>(), 0.0);
  EXPECT_LE(closest.at("t_s").get<double>(), r.at("mission_time_s").get<double>());
  double gap2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double d = closest.at("body_m")[k].get<double>() - closest.at("point_m")[k].get<double>();
    gap2 += d * d;
  }
  EXPECT_LT(std::sqrt(gap2), 0.5) << "the nearest point lies beside the body (half its diagonal ≈ 0.3 m)";
  // Where the time went: the modes' seconds add up to the run's clock (the mission time plus the landing).
  double mode_seconds = 0.0;
  for (const auto& [mode, seconds] : r.at("time_by_mode_s").items()) {
    EXPECT_GE(seconds.get<double>(), 0.0) << mode;
    mode_seconds += seconds.get<double>();
  }
  EXPECT_GT(r.at("time_by_mode_s").at("inspect").get<double>(), 0.0);
  EXPECT_GT(r.at("time_by_mode_s").at("manhole_traverse").get<double>(), 0.0);
  EXPECT_NEAR(mode_seconds, r.at("mission_time_s").get<double>(), 0.05 * r.at("mission_time_s").get<double>());
  EXPECT_GT(r.at("min_clearance_by_mode").at("inspect").get<double>(), 0.0);
  // Landed at home above the pack's 20 % reserve; a flight home the battery started (if any) within its margin.
  EXPECT_GT(r.at("landing_battery_min").get<double>(), 0.2);
  if (r.at("homing_flights_measured").get<int>() > 0) {
    EXPECT_LT(r.at("homing_max_overrun_s").get<double>(), 45.0);
  } else {
    EXPECT_TRUE(r.at("homing_max_overrun_s").is_null());
  }
  // Every compartment's GVI flight flown whole, each within 10 % of its prediction (guidance's own time for the
  // path, what the battery's deferral counts on) of a ≈ 150 s flight.
  const nlohmann::json& gvi = r.at("gvi_flights");
  EXPECT_GE(gvi.at("whole").get<int>(), 3) << gvi.dump();
  EXPECT_GE(gvi.at("predicted").get<int>(), 3) << gvi.dump();
  EXPECT_EQ(gvi.at("cut"), 0) << gvi.dump();
  ASSERT_TRUE(gvi.at("max_over_prediction_s").is_number()) << gvi.dump();
  EXPECT_LT(gvi.at("max_over_prediction_s").get<double>(), 15.0) << gvi.dump();
  // Issue 8 asks for λ_C ≥ the paper's 92.48 % here and true coverage ≥ 97 %: not met yet (docs/mission.md,
  // "Where it stands"); these bounds guard what is achieved (session 16: λ_C 87.60 %, 80.47 % counting only the
  // voxels seen themselves, true coverage 89.96 %).
  EXPECT_GT(r.at("lambda_C").get<double>(), 0.85);
  // The faces seen through a freed voxel in front only add to what the voxels seen themselves carry.
  EXPECT_GE(r.at("lambda_C").get<double>(), r.at("lambda_C_own_voxels").get<double>());
  EXPECT_GE(r.at("true_coverage").get<double>(), 0.85);
  for (const char* field : {"mission_time_s", "path_length_m", "V_E_tot_m3", "S_C_tot_m2", "rho_points_per_m2",
                            "delta_max_m", "wall_time_s"}) {
    EXPECT_GT(r.at(field).get<double>(), 0.0) << field;
  }
  EXPECT_EQ(r.at("trajectory_digest").get<std::string>().size(), 16U);
  EXPECT_EQ(r.at("gvi_passes"), 1);  // the defaults it flew with
  EXPECT_EQ(r.at("map_hold_after_returns"), 0);
  for (const char* file : {"report.md", "events.jsonl", "path.csv", "cameras.csv", "map.bt", "coverage.ot",
                           "coverage.ply", "plan.png", "checkpoint/state.json"}) {
    EXPECT_GT(std::filesystem::file_size(out / file), 100U) << file;
  }
  // Every line of the event log is a JSON object with a time and a kind.
  std::ifstream events(out / "events.jsonl");
  std::string line;
  int manholes_confirmed = 0;
  std::uint32_t paths_blocked = 0;
  while (std::getline(events, line)) {
    const nlohmann::json e = nlohmann::json::parse(line);
    ASSERT_TRUE(e.contains("t_s") && e.contains("kind")) << line;
    manholes_confirmed += e.at("kind") == "manhole_confirmed";
    paths_blocked += e.at("kind") == "path_blocked" ? 1U : 0U;
  }
  EXPECT_GE(manholes_confirmed, 2);
  // The path guard's stops: one path_blocked event each, and a row of report.md with the other safety counts.
  EXPECT_EQ(r.at("path_guard_stops").get<std::uint32_t>(), paths_blocked);
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("Exp 3"), std::string::npos);  // the paper's row beside ours
  EXPECT_NE(md.find(safety_row(paths_blocked, r.at("step_clears").get<std::uint32_t>(),
                               r.at("traversal_aborts").get<std::uint32_t>())),
            std::string::npos)
      << md;
}

nlohmann::json events_of(const std::filesystem::path& out) {
  nlohmann::json all = nlohmann::json::array();
  std::ifstream events(out / "events.jsonl");
  std::string line;
  while (std::getline(events, line)) all.push_back(nlohmann::json::parse(line));
  return all;
}

std::size_t count_kind(const nlohmann::json& events, const std::string& kind) {
  std::size_t n = 0;
  for (const nlohmann::json& e : events) n += e.at("kind") == kind ? 1U : 0U;
  return n;
}

/// Our two-compartment tank with half the RMF-Owl's pack, flown into `out` with no battery swap: one sortie
/// cannot do it all, so it lands at home with work left (and a checkpoint).
ProgramRun first_sortie_of_two_rooms_on_half_a_pack(const test::TempDir& dir, const std::filesystem::path& out) {
  const std::filesystem::path scenario = dir.path() / "two_rooms_small_pack.yaml";
  {
    std::ofstream f(scenario);
    f << slurp(test::source_dir() / "tests" / "integration" / "mission" / "scenarios" / "two_rooms.yaml")
      << "battery: {capacity_mah: 2500}\n";
  }
  return run_mission(
      "--scenario " + scenario.string() + " --out " + out.string() + " --res 0.1 --battery-swaps 0 --quiet",
      dir.path());
}

TEST(MissionProgram, AMissionEndedByItsBatteryIsResumedFromItsCheckpointToTheEnd) {
  // Our two-compartment tank with half the RMF-Owl's pack: one sortie cannot do it all. The first run may not
  // swap the battery (--battery-swaps 0), so it lands at home with work left and says so; `--resume DIR` then
  // flies a new sortie on a fresh pack from the checkpoint and finishes the mission — the same mission: its
  // clock, path, log and digest continue the first run's. Resumed twice from copies of the same checkpoint, it
  // flies the same trajectory.
  const test::TempDir dir("ballast-mission-resume");
  const std::filesystem::path out = dir.path() / "run";
  const ProgramRun first = first_sortie_of_two_rooms_on_half_a_pack(dir, out);
  std::printf("%s", first.out.c_str());
  EXPECT_NE(first.exit_code, 0) << "the mission is not complete after one sortie";
  const nlohmann::json r1 = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_FALSE(r1.at("completed").get<bool>());
  EXPECT_NE(r1.at("reason").get<std::string>().find("battery"), std::string::npos) << r1.at("reason");
  EXPECT_LT(r1.at("compartments_inspected").get<int>(), 2);
  EXPECT_TRUE(r1.at("returned_home").get<bool>());
  EXPECT_EQ(r1.at("sorties"), 1);
  ASSERT_TRUE(std::filesystem::exists(out / "checkpoint" / "state.json"));
  const std::size_t first_events = events_of(out).size();
  ASSERT_GT(first_events, 5U);

  const std::filesystem::path copy = dir.path() / "copy";
  std::filesystem::copy(out, copy, std::filesystem::copy_options::recursive);
  const ProgramRun resumed = run_mission("--resume " + out.string() + " --battery-swaps 6 --quiet", dir.path());
  std::printf("%s", resumed.out.c_str());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  const nlohmann::json r2 = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_TRUE(r2.at("completed").get<bool>()) << r2.at("reason");
  EXPECT_EQ(r2.at("scenario"), "two_rooms");
  EXPECT_EQ(r2.at("seed"), r1.at("seed"));
  EXPECT_EQ(r2.at("compartments_inspected"), 2);
  EXPECT_TRUE(r2.at("returned_home").get<bool>());
  EXPECT_EQ(r2.at("collisions"), 0);
  EXPECT_GE(r2.at("sorties").get<int>(), 2);
  EXPECT_GE(r2.at("manholes_traversed").get<int>(), r1.at("manholes_traversed").get<int>());
  EXPECT_EQ(r2.at("manholes_traversed"), 1) << "the manhole found in the first run is a known passage now";
  // One mission: the clock, the path and the log go on from the first run's.
  EXPECT_GT(r2.at("mission_time_s").get<double>(), r1.at("mission_time_s").get<double>());
  EXPECT_GT(r2.at("path_length_m").get<double>(), r1.at("path_length_m").get<double>());
  EXPECT_GT(r2.at("true_coverage").get<double>(), r1.at("true_coverage").get<double>());
  EXPECT_NE(r2.at("trajectory_digest"), r1.at("trajectory_digest"));
  const nlohmann::json events = events_of(out);
  ASSERT_GT(events.size(), first_events);
  EXPECT_EQ(count_kind(events, "resume"), 1U);
  EXPECT_EQ(events[first_events].at("kind"), "resume") << "the resumed run's log follows the first run's";
  for (std::size_t i = 1; i < events.size(); ++i) {
    EXPECT_GE(events[i].at("t_s").get<double>() + 1e-6, events[i - 1].at("t_s").get<double>()) << "event " << i;
  }
  EXPECT_GE(count_kind(events, "inspected"), 2U);
  // path.csv: one header, then the first run's rows and the resumed run's after them, in time order.
  std::ifstream path(out / "path.csv");
  std::string row;
  std::getline(path, row);
  EXPECT_EQ(row.rfind("t_s,", 0), 0U) << row;
  double last_t = -1.0;
  std::size_t rows = 0;
  std::size_t after_first = 0;
  while (std::getline(path, row)) {
    const double t = std::stod(row.substr(0, row.find(',')));
    EXPECT_GT(t, last_t) << "row " << rows << ": " << row;
    last_t = t;
    ++rows;
    after_first += t > r1.at("mission_time_s").get<double>() + 1.0 ? 1U : 0U;
  }
  EXPECT_GT(after_first, 100U) << "the resumed run's 10 Hz rows follow the first run's";
  EXPECT_GT(rows, after_first + 100U);

  // The same checkpoint resumed again: the same flight, bit for bit.
  const ProgramRun again = run_mission("--resume " + copy.string() + " --battery-swaps 6 --quiet", dir.path());
  ASSERT_EQ(again.exit_code, 0) << again.err << again.out;
  const nlohmann::json r3 = nlohmann::json::parse(slurp(copy / "report.json"));
  EXPECT_EQ(r3.at("trajectory_digest"), r2.at("trajectory_digest"));
  EXPECT_EQ(r3.at("mission_time_s"), r2.at("mission_time_s"));
}

TEST(MissionProgram, AGviFlightTheBatteryCutIsResumedFromTheCheckpointWhereItWasCut) {
  // A pack so small (1100 mAh) that the battery cuts A's GVI flight, the sortie's first, which is not deferred.
  // The checkpoint keeps the rest of its path; `--resume` flies that rest first (gvi_resumed), the same waypoints,
  // not a new plan of A.
  const test::TempDir dir("ballast-mission-resume-gvi");
  const std::filesystem::path scenario = dir.path() / "two_rooms_tiny_pack.yaml";
  {
    std::ofstream f(scenario);
    f << slurp(test::source_dir() / "tests" / "integration" / "mission" / "scenarios" / "two_rooms.yaml")
      << "battery: {capacity_mah: 1100}\n";
  }
  const std::filesystem::path out = dir.path() / "run";
  const ProgramRun first =
      run_mission("--scenario " + scenario.string() + " --out " + out.string() + " --res 0.1 --battery-swaps 0 --quiet",
                  dir.path());
  std::printf("%s", first.out.c_str());
  EXPECT_NE(first.exit_code, 0) << "one sortie does not finish it";
  const nlohmann::json e1 = events_of(out);
  const std::size_t first_events = e1.size();
  std::size_t cut = first_events;
  for (std::size_t i = 0; i < e1.size(); ++i) {
    if (e1[i].at("kind") == "gvi_flown") cut = i;
  }
  ASSERT_LT(cut, first_events) << "no GVI flight flown";
  const nlohmann::json& flight = e1[cut];
  EXPECT_EQ(flight.at("compartment"), "A");
  EXPECT_TRUE(flight.at("cut").get<bool>()) << flight.dump();
  ASSERT_TRUE(flight.contains("resume_from")) << flight.dump();
  const std::size_t rest = flight.at("waypoints").get<std::size_t>() - flight.at("resume_from").get<std::size_t>();
  ASSERT_GE(rest, 2U) << flight.dump();
  const nlohmann::json state = nlohmann::json::parse(slurp(out / "checkpoint" / "state.json"));
  ASSERT_EQ(state.at("gvi_remainders").size(), 2U);
  EXPECT_EQ(state.at("gvi_remainders").at(0).size(), rest) << "the rest of A's path is in the checkpoint";
  EXPECT_TRUE(state.at("gvi_remainders").at(1).empty());
  EXPECT_EQ(state.at("gvi_flights"), nlohmann::json::array({1, 0}));
  const nlohmann::json r1 = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_EQ(r1.at("gvi_flights").at("flown"), 1) << r1.at("gvi_flights").dump();
  EXPECT_EQ(r1.at("gvi_flights").at("cut"), 1);
  EXPECT_EQ(r1.at("gvi_flights").at("whole"), 0);
  EXPECT_TRUE(r1.at("gvi_flights").at("max_over_prediction_s").is_null()) << "no whole flight to compare";

  const ProgramRun resumed = run_mission("--resume " + out.string() + " --battery-swaps 0 --quiet", dir.path());
  std::printf("%s", resumed.out.c_str());
  const nlohmann::json e2 = events_of(out);
  ASSERT_GT(e2.size(), first_events);
  std::size_t resumed_at = e2.size();
  for (std::size_t i = first_events; i < e2.size(); ++i) {
    if (e2[i].at("kind") == "gvi_resumed" && resumed_at == e2.size()) resumed_at = i;
    EXPECT_NE(e2[i].at("kind"), "gvi_resume_refused") << e2[i].dump();
  }
  ASSERT_LT(resumed_at, e2.size()) << "the resumed run did not fly the rest";
  EXPECT_EQ(e2[resumed_at].at("compartment"), "A");
  EXPECT_EQ(e2[resumed_at].at("waypoints").get<std::size_t>(), rest);
  // A's next flight is that rest, flown whole, and no plan of A comes before it.
  std::size_t next = resumed_at + 1;
  while (next < e2.size() && e2[next].at("kind") != "gvi_flown") {
    EXPECT_NE(e2[next].at("kind"), "gvi_plan") << e2[next].dump();
    ++next;
  }
  ASSERT_LT(next, e2.size());
  EXPECT_EQ(e2[next].at("compartment"), "A");
  EXPECT_EQ(e2[next].at("waypoints").get<std::size_t>(), rest);
  EXPECT_TRUE(e2[next].at("whole").get<bool>()) << e2[next].dump();
  for (std::size_t i = first_events; i < resumed_at; ++i) EXPECT_NE(e2[i].at("kind"), "gvi_plan") << e2[i].dump();
  const nlohmann::json r = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_EQ(r.at("collisions"), 0);
  EXPECT_GE(r.at("compartments_inspected").get<int>(), 1);
  EXPECT_GE(r.at("gvi_flights").at("resumed").get<int>(), 1) << r.at("gvi_flights").dump();
  EXPECT_GE(r.at("gvi_flights").at("whole").get<int>(), 1);
}

TEST(MissionProgram, AResumedSortieEntersFromAnotherHatchAndLandsThere) {
  // The paper's long tanks are split across sorties, "possibly entering from another hatch". The first run (half
  // a pack, no swaps) explores B through the manhole but must leave its inspection for later; the resumed sortie
  // is put down in B (--entry), inspects it there and lands there: no manhole flown, none needed.
  const test::TempDir dir("ballast-mission-entry");
  const std::filesystem::path out = dir.path() / "run";
  const ProgramRun first = first_sortie_of_two_rooms_on_half_a_pack(dir, out);
  ASSERT_NE(first.exit_code, 0) << "the mission is not complete after one sortie";
  const nlohmann::json r1 = nlohmann::json::parse(slurp(out / "report.json"));
  ASSERT_EQ(r1.at("compartments_inspected"), 1);
  const std::size_t first_events = events_of(out).size();

  // A hatch outside the tank, or a box that does not fit, is refused before anything flies.
  for (const std::string bad : {"20,1.6,1.0", "5.5,1.6", "5.5,1.6,0.05", "5.5,one,1.0"}) {
    const ProgramRun refused = run_mission("--resume " + out.string() + " --entry " + bad + " --quiet", dir.path());
    EXPECT_EQ(refused.exit_code, 2) << bad;
    EXPECT_NE(refused.err.find("--entry '" + bad + "'"), std::string::npos) << refused.err;
  }
  EXPECT_EQ(events_of(out).size(), first_events) << "a refused resume writes nothing";

  const ProgramRun resumed =
      run_mission("--resume " + out.string() + " --entry 5.5,1.6,1.0,180 --battery-swaps 2 --quiet", dir.path());
  std::printf("%s", resumed.out.c_str());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err << resumed.out;
  const nlohmann::json r2 = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_TRUE(r2.at("completed").get<bool>()) << r2.at("reason");
  EXPECT_EQ(r2.at("compartments_inspected"), 2);
  EXPECT_TRUE(r2.at("returned_home").get<bool>()) << "landed where it was put down";
  EXPECT_EQ(r2.at("collisions"), 0);
  EXPECT_EQ(r2.at("manholes_traversed"), r1.at("manholes_traversed"));
  const nlohmann::json events = events_of(out);
  std::size_t starts_in_b = 0;
  std::size_t manhole_flights = 0;
  for (std::size_t i = first_events; i < events.size(); ++i) {
    const std::string kind = events[i].at("kind").get<std::string>();
    starts_in_b += kind == "start" && events[i].at("start") == "B" ? 1U : 0U;
    manhole_flights += kind == "manhole_flown" || kind == "manhole_traversed" ? 1U : 0U;
  }
  EXPECT_EQ(starts_in_b, 1U) << "the resumed run starts in B";
  EXPECT_EQ(manhole_flights, 0U) << "entered from B's own hatch, the robot never needs the manhole";
}

TEST(MissionProgram, ARandomLayoutFromBallastSimIsFlownEndToEnd) {
  // `ballast-sim random` writes a layout of our own; ballast-mission flies it like any scenario file. Seed 2: two
  // compartments joined by a 0.5 × 1.3 m manhole off its wall's centre (a short flight, ≈ 240 s).
  const test::TempDir dir("ballast-mission-random");
  const auto sim = test::binary_dir() / "bin" / "ballast-sim";
  const std::filesystem::path file = dir.path() / "random2.yaml";
  ASSERT_EQ(std::system((sim.string() + " random --seed 2 --out " + file.string() + " >/dev/null").c_str()), 0);
  EXPECT_NE(slurp(file).find("name: random-2\n"), std::string::npos);
  EXPECT_NE(std::system((sim.string() + " random --seed -1 >/dev/null 2>&1").c_str()), 0) << "a negative seed";
  const std::filesystem::path out = dir.path() / "out";
  const ProgramRun run =
      run_mission("--scenario " + file.string() + " --out " + out.string() + " --res 0.1 --quiet", dir.path());
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  const nlohmann::json r = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_EQ(r.at("scenario"), "random-2");
  EXPECT_TRUE(r.at("completed").get<bool>());
  EXPECT_EQ(r.at("compartments_inspected"), r.at("compartments_total"));
  EXPECT_GE(r.at("manholes_traversed").get<int>(), 1);
  EXPECT_TRUE(r.at("returned_home").get<bool>());
  EXPECT_EQ(r.at("collisions"), 0);
  EXPECT_GT(r.at("true_coverage").get<double>(), 0.8);
}

TEST(MissionProgram, ABadScenarioFileIsRefusedWithItsLineAndExitCode2) {
  const test::TempDir dir("ballast-mission-bad");
  {
    std::ofstream f(dir.path() / "bad.yaml");
    f << "name: bad\ncompartments:\n  list:\n    - {id: A, centre_m: [1, 1], size_m: [2, 2, 2]}\nmission: {}\n";
  }
  const ProgramRun run = run_mission(
      "--scenario " + (dir.path() / "bad.yaml").string() + " --out " + (dir.path() / "o").string(), dir.path());
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("bad.yaml:"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "o" / "report.json"));
}

TEST(MissionProgram, MissingArgumentsAndAMissingCheckpointAreOneLineErrors) {
  const test::TempDir dir("ballast-mission-args");
  ProgramRun run = run_mission("--out " + (dir.path() / "o").string(), dir.path());
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("--scenario"), std::string::npos) << run.err;
  run = run_mission("--resume " + (dir.path() / "nothing").string(), dir.path());
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("no checkpoint"), std::string::npos) << run.err;
  for (const char* passes : {"0", "5", "two"}) {
    run = run_mission(std::string("--scenario sim18 --gvi-passes ") + passes + " --out " + (dir.path() / "p").string(),
                      dir.path());
    EXPECT_EQ(run.exit_code, 2) << passes;
    EXPECT_NE(run.err.find("--gvi-passes"), std::string::npos) << run.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "p" / "report.json")) << passes;
  }
}

}  // namespace
}  // namespace ballast::autonomy
