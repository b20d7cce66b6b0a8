// The mission end to end in the lockstep simulator (issue 8): a two-compartment tank through a manhole, a
// compartment that cannot be reached, battery sorties, determinism. The scenarios are our own
// (tests/integration/mission/scenarios), not the paper's, so nothing here is tuned to the built-in four.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "autonomy/mission_log.hpp"
#include "autonomy/mission_report.hpp"
#include "autonomy/mission_runner.hpp"
#include "sim/scenario.hpp"
#include "sitl/harness.hpp"
#include "support/paths.hpp"

namespace ballast::autonomy {
namespace {

sim::Scenario load(const std::string& file) {
  auto s = sim::load_scenario(test::source_dir() / "tests/integration/mission/scenarios" / file);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? s.value() : sim::Scenario{};
}

/// Records events and the digest in memory.
class Collect final : public MissionObserver {
 public:
  void on_event(const MissionEvent& e) override {
    kinds.push_back(e.kind);
    if (hook) hook(e);
    if (e.kind == "flight_failed") failed_flights.push_back(e.json);
    if (e.kind == "manhole_flown") flown.push_back(e.json);
    if (e.kind == "explored") explored.push_back(e.json);
    if (e.kind == "open_window") windows.push_back(e.json);
    if (e.kind == "gvi_flown") gvi_flights.push_back(e.json);
    if (e.kind == "gvi_deferred") deferrals.push_back(e.json);
    std::printf("[ event %7.1f s ] %s: %s\n", ns_to_seconds(e.stamp_ns), e.kind.c_str(), e.detail.c_str());
  }
  void on_tick(TimeNs now, const Pose& pose, mission::Mode mode, std::int32_t) override {
    digest.add(now, pose);
    // On the global graph's routes, in flight: how far the body turned off the axes (MissionConfig::
    // route_axis_heading; the graph checks the routes with the axis-aligned box).
    const bool route = mode == mission::Mode::kTransit || mode == mission::Mode::kReturnHome;
    if (route && last_tick_ns_ > 0 && now > last_tick_ns_) {
      const double speed_mps = (pose.position - last_position_).norm() / ns_to_seconds(now - last_tick_ns_);
      if (speed_mps > 0.3) {
        ++route_ticks_in_flight;
        const double off = std::abs(wrap_angle_rad(pose.yaw_rad() - mission::nearest_axis_heading(pose.yaw_rad())));
        route_max_off_axis_rad = std::max(route_max_off_axis_rad, off);
      }
    }
    last_tick_ns_ = now;
    last_position_ = pose.position;
  }
  void on_progress(const MissionProgress&) override {}
  [[nodiscard]] std::size_t count(const std::string& kind) const {
    return static_cast<std::size_t>(std::count(kinds.begin(), kinds.end(), kind));
  }
  std::vector<std::string> kinds;
  std::vector<std::string> failed_flights;        ///< the JSON fields of each flight_failed event
  std::vector<std::string> flown;                 ///< ... and of each manhole_flown event
  std::vector<std::string> explored;              ///< ... and of each explored event
  std::vector<std::string> windows;               ///< ... and of each open_window event
  std::vector<std::string> gvi_flights;           ///< ... and of each gvi_flown event
  std::vector<std::string> deferrals;             ///< ... and of each gvi_deferred event
  std::function<void(const MissionEvent&)> hook;  ///< called on every event, before it is printed
  TrajectoryDigest digest;
  std::size_t route_ticks_in_flight = 0;  ///< ticks in transit or return home faster than 0.3 m/s
  double route_max_off_axis_rad = 0.0;    ///< the body's largest yaw off the nearest axis in those ticks

 private:
  TimeNs last_tick_ns_ = 0;
  Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();
};

sitl::HarnessOptions fast_options() {
  sitl::HarnessOptions o;
  o.map_resolution_m = 0.1;
  o.simulator.imu = false;
  return o;
}

struct Flown {
  MissionOutcome outcome;
  std::size_t collisions = 0;
  double true_coverage = 0.0;
  std::string digest;
  Collect events;
};

Flown fly(sim::Scenario scenario, const MissionConfig& config, sitl::HarnessOptions options = fast_options(),
          const std::function<void(MissionRunner&, sitl::Harness&, Collect&)>& before_run = {}) {
  Flown f;
  auto h = sitl::Harness::create(scenario, options);
  EXPECT_TRUE(h.ok()) << (h.ok() ? "" : h.error().message);
  if (!h.ok()) return f;
  auto runner = MissionRunner::create(**h, config, &f.events);
  EXPECT_TRUE(runner.ok()) << (runner.ok() ? "" : runner.error().message);
  if (!runner.ok()) return f;
  if (before_run) before_run(**runner, **h, f.events);
  f.outcome = (*runner)->run();
  f.collisions = (*h)->collisions();
  f.true_coverage = (*h)->simulator().coverage().true_coverage();
  f.digest = f.events.digest.hex();
  std::printf("[ mission ] %s: %s, %zu/%zu inspected, %u manholes, home %d, %.1f s, true coverage %.3f, digest %s\n",
              scenario.name.c_str(), f.outcome.reason.c_str(), f.outcome.compartments_inspected,
              f.outcome.compartments_total, f.outcome.manholes_traversed, f.outcome.returned_home ? 1 : 0,
              ns_to_seconds(f.outcome.mission_time_ns), f.true_coverage, f.digest.c_str());
  return f;
}

TEST(MissionSitl, AFailedFlightLogsTheRouteItFlew) {
  // VE paths given 0.5 s each time out: every one is a failed flight, and its event carries the route (what was
  // planned, for a replay against the structure). The mission's clock runs out after 20 s and it goes home.
  sim::Scenario s = load("two_rooms.yaml");
  MissionConfig config;
  config.ve_flight_timeout_s = 0.5;
  config.ve_max_iterations = 3;
  config.max_mission_seconds = 20.0;
  const Flown f = fly(s, config);
  EXPECT_EQ(f.collisions, 0U);
  ASSERT_FALSE(f.events.failed_flights.empty());
  const std::string& json = f.events.failed_flights.front();
  EXPECT_NE(json.find("\"what\":\"VE path\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"outcome\":\"timeout\""), std::string::npos) << json;
  const std::size_t route = json.find("\"route\":[[");
  ASSERT_NE(route, std::string::npos) << json;
  // The waypoints from `route_first` (48 before the one guidance was flying to, `target_waypoint`) to the end or
  // 64 of them, as [x,y,z] triples of three numbers each.
  const auto field = [&json](const char* name) {
    const std::string key = std::string("\"") + name + "\":";
    const std::size_t at = json.find(key);
    return at == std::string::npos ? -1 : std::atoi(json.c_str() + at + key.size());
  };
  const int waypoints = field("waypoints");
  const int target = field("target_waypoint");
  const int first = field("route_first");
  ASSERT_GT(waypoints, 0) << json;
  ASSERT_GE(target, 0) << json;
  ASSERT_LT(target, waypoints) << json;
  EXPECT_EQ(first, std::max(0, target - 48)) << json;
  const int logged = std::min(waypoints, first + 64) - first;
  const std::string body = json.substr(route + 9);
  EXPECT_EQ(static_cast<int>(std::count(body.begin(), body.end(), '[')), logged) << json;
  EXPECT_EQ(static_cast<int>(std::count(body.begin(), body.end(), ',')), 3 * logged - 1) << json;
}

TEST(MissionSitl, TheFirstLookInsideACompartmentFliesVeEvenWhereItLooksExplored) {
  // Γ_VE,min so high that no iteration ever finds more: the compartment looks explored on arrival. The first
  // look's own minimum (MissionConfig::ve_first_look_min_gain_m3) still flies one VE path from inside; without
  // it VE flies none. The mission's clock stops it soon after.
  const sim::Scenario s = load("two_rooms.yaml");
  MissionConfig config;
  config.ve.min_gain_m3 = 1e6;
  config.max_mission_seconds = 15.0;
  const auto first_explored = [](const Flown& f) {
    return f.events.explored.empty() ? std::string() : f.events.explored.front();
  };
  const Flown looked = fly(s, config);
  config.ve_first_look_min_gain_m3 = -1.0;
  const Flown not_looked = fly(s, config);
  EXPECT_EQ(looked.collisions + not_looked.collisions, 0U);
  EXPECT_NE(first_explored(looked).find("\"iterations\":1,"), std::string::npos) << first_explored(looked);
  EXPECT_NE(first_explored(not_looked).find("\"iterations\":0,"), std::string::npos) << first_explored(not_looked);
}

/// Six battery swaps allowed, a GVI flight the battery cannot finish deferred by `defer_factor` (0: the battery
/// cuts it), for two_rooms on a small pack.
MissionConfig small_pack_config(double defer_factor) {
  MissionConfig config;
  config.max_battery_swaps = 6;
  config.gvi_defer_factor = defer_factor;
  return config;
}

TEST(MissionSitl, TwoCompartmentsThroughADetectedManholeAcrossBatterySortiesAndHome) {
  sim::Scenario s = load("two_rooms.yaml");
  // A pack of half the RMF-Owl's: about 4 minutes of flight above its 20 % reserve, less than the mission
  // needs, so a sortie ends at home on the battery, the pack is swapped and the next one finishes the job.
  s.battery.capacity_mah = 2500;
  const MissionConfig config = small_pack_config(0.0);  // the battery cuts the flight it is in (a test below defers)
  const Flown f = fly(s, config);
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, 2U);
  EXPECT_EQ(f.outcome.manholes_traversed, 1U);  // found once; flown again as a known passage
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.collisions, 0U);
  EXPECT_GE(f.outcome.sorties, 2U);
  EXPECT_GE(f.events.count("battery_reserve"), 1U);
  EXPECT_GE(f.events.count("manhole_flown"), 1U);
  ASSERT_FALSE(f.outcome.passages.empty());
  // The manhole was found where the scenario put it: 0.5 m off the wall's centre (y = 1.6 + 0.5), sill 0.5 m,
  // 0.9 m tall (centre z = 0.95), in the wall at x ≈ 3.61.
  const mission::OpeningCandidate& o = f.outcome.passages.front().opening;
  EXPECT_NEAR(o.centre_enu.x(), 3.61, 0.1);
  EXPECT_NEAR(o.centre_enu.y(), 2.1, 0.1);
  EXPECT_NEAR(o.centre_enu.z(), 0.95, 0.1);
  EXPECT_NEAR(o.width_m, 0.6, 0.08);
  EXPECT_EQ(f.events.count("manhole_confirmed"), 1U);
  EXPECT_GE(f.true_coverage, 0.8);
  // Every sortie lands at home (a landed event each), above the pack's reserve: the battery check turned the robot
  // home in time, and its flight home took no longer than the estimate plus the margin kept for it.
  EXPECT_EQ(f.events.count("landed"), f.outcome.sorties);
  EXPECT_GE(f.outcome.homing_flights_measured, 1U);
  EXPECT_GT(f.outcome.min_landing_battery_fraction, s.battery.reserve_fraction);
  EXPECT_LT(f.outcome.homing_max_overrun_s, config.homing_margin_s);
}

/// The number after `"name":` in a JSON fields string (NaN when absent).
double json_number(const std::string& json, const char* name) {
  const std::string key = std::string("\"") + name + "\":";
  const std::size_t at = json.find(key);
  return at == std::string::npos ? std::numeric_limits<double>::quiet_NaN() : std::atof(json.c_str() + at + key.size());
}

TEST(MissionSitl, AGviFlightTheBatteryCutIsResumedByTheNextSortieWhereItWasCut) {
  // The small pack of the test above, no deferral: the battery cuts B's GVI flight. The next sortie flies the rest
  // of that same path, from the start of the leg it was cut on (gvi_resumed), checked free on the map it has then.
  // Without resumption the next sortie plans B again, as a residual of what the cut flight saw.
  sim::Scenario s = load("two_rooms.yaml");
  s.battery.capacity_mah = 2500;
  MissionConfig config = small_pack_config(0.0);
  const Flown resumed = fly(s, config);
  config.gvi_resume_cut_flights = false;
  const Flown replanned = fly(s, config);
  for (const Flown* f : {&resumed, &replanned}) {
    EXPECT_TRUE(f->outcome.completed) << f->outcome.reason;
    EXPECT_EQ(f->collisions, 0U);
    EXPECT_EQ(f->outcome.sorties, 2U);
  }
  // Resumed: the cut flight names where the next sortie takes it up; that sortie flies the rest whole and plans
  // nothing more for B (one pass).
  ASSERT_EQ(resumed.events.gvi_flights.size(), 3U);
  const std::string& cut = resumed.events.gvi_flights[1];
  EXPECT_NE(cut.find("\"compartment\":\"B\""), std::string::npos) << cut;
  EXPECT_NE(cut.find("\"cut\":true"), std::string::npos) << cut;
  const double waypoints = json_number(cut, "waypoints");
  const double from = json_number(cut, "resume_from");
  ASSERT_TRUE(std::isfinite(from)) << cut;
  EXPECT_GT(from, 0.0) << cut;
  EXPECT_LT(from, waypoints - 1.0) << cut;
  EXPECT_EQ(resumed.events.count("gvi_resumed"), 1U);
  EXPECT_EQ(resumed.events.count("gvi_resume_refused"), 0U);
  // The outcome's tally (report.json's gvi_flights) counts the same: A whole, B cut, B's rest resumed whole.
  EXPECT_EQ(resumed.outcome.gvi.flown, 3U);
  EXPECT_EQ(resumed.outcome.gvi.cut, 1U);
  EXPECT_EQ(resumed.outcome.gvi.resumed, 1U);
  EXPECT_EQ(resumed.outcome.gvi.whole, 2U);
  const std::string& rest = resumed.events.gvi_flights[2];
  EXPECT_NE(rest.find("\"whole\":true"), std::string::npos) << rest;
  EXPECT_EQ(json_number(rest, "waypoints"), waypoints - from) << rest;
  const auto& k = resumed.events.kinds;
  const auto resume = std::find(k.begin(), k.end(), "gvi_resumed");
  EXPECT_EQ(std::count(k.begin(), resume, "sortie"), 1) << "resumed by the second sortie";
  EXPECT_EQ(std::count(resume, k.end(), "gvi_plan"), 0) << "no new plan of B";
  // Replanned: the same cut, then a new plan of B, flown whole; it flies longer than the rest of the cut path.
  ASSERT_EQ(replanned.events.gvi_flights.size(), 3U);
  EXPECT_EQ(replanned.events.count("gvi_resumed"), 0U);
  const std::string& replanned_cut = replanned.events.gvi_flights[1];
  EXPECT_EQ(json_number(replanned_cut, "flown_s"), json_number(cut, "flown_s")) << "the same first sortie";
  EXPECT_NE(replanned_cut.find("\"cut\":true"), std::string::npos) << replanned_cut;
  EXPECT_EQ(replanned_cut.find("resume_from"), std::string::npos) << replanned_cut;
  const double rest_s = json_number(rest, "flown_s");
  const double residual_s = json_number(replanned.events.gvi_flights[2], "flown_s");
  std::printf("[ resume ] B's rest %.1f s (%g waypoints), a residual plan instead %.1f s; missions %.1f and %.1f s\n",
              rest_s, waypoints - from, residual_s, ns_to_seconds(resumed.outcome.mission_time_ns),
              ns_to_seconds(replanned.outcome.mission_time_ns));
  EXPECT_LT(rest_s, residual_s);
  EXPECT_LT(resumed.outcome.mission_time_ns, replanned.outcome.mission_time_ns);
}

TEST(MissionSitl, ACutGviFlightsRestNoLongerFreeIsFlownInItsFreeStretchesAndRoundTheBlockedSegment) {
  // The cut of the test above; when the second sortie has explored its way back into B, a new obstacle is put on
  // the map across the middle of B's rest (a 0.3 m cube of occupied voxels at a segment's midpoint), as a
  // structure the LiDAR had not mapped at plan time would be. The rest is flown in the stretches still free either
  // side of it (a waypoint between two blocked segments a stretch of its own), the way between round the cube on
  // the global graph: no waypoint of it is lost, and no residual plan follows.
  sim::Scenario s = load("two_rooms.yaml");
  s.battery.capacity_mah = 2500;
  const MissionConfig config = small_pack_config(0.0);
  std::size_t rest_size = 0;
  std::size_t blocked_segment = 0;
  const auto obstacle = [&](MissionRunner& r, sitl::Harness& h, Collect& events) {
    events.hook = [&r, &h, &events, &rest_size, &blocked_segment](const MissionEvent& e) {
      const mission::Path& rest = r.gvi_remainders()[1];
      if (rest_size > 0 || e.kind != "explored" || events.count("sortie") == 0 || rest.size() < 8) return;
      rest_size = rest.size();
      blocked_segment = rest.size() / 2;
      const Eigen::Vector3d mid =
          0.5 * (rest[blocked_segment].position_enu_m + rest[blocked_segment + 1].position_enu_m);
      const double step = h.map().grid().resolution_m();
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            map::Index3 i;
            if (h.map().grid().index_of(mid + step * Eigen::Vector3d(dx, dy, dz), &i)) {
              h.map().set_log_odds(h.map().grid().linear(i), 3.47f);  // 0.97, the clamp
            }
          }
    };
  };
  const Flown f = fly(s, config, fast_options(), obstacle);
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.collisions, 0U);
  ASSERT_GT(rest_size, 0U) << "no rest to block";
  ASSERT_EQ(f.events.count("gvi_resumed"), 1U);
  EXPECT_EQ(f.events.count("gvi_resume_refused"), 0U);
  // The flights after the cut: the stretches, each whole, their waypoints adding up to the rest's.
  ASSERT_GE(f.events.gvi_flights.size(), 4U) << "at least two stretches";
  double waypoints = 0.0;
  for (std::size_t i = 2; i < f.events.gvi_flights.size(); ++i) {
    const std::string& g = f.events.gvi_flights[i];
    EXPECT_NE(g.find("\"whole\":true"), std::string::npos) << g;
    EXPECT_EQ(g.find("model_s"), std::string::npos) << "a stretch of the rest, not a new plan: " << g;
    waypoints += json_number(g, "waypoints");
  }
  EXPECT_EQ(waypoints, static_cast<double>(rest_size));
  EXPECT_EQ(f.events.count("gvi_plan"), 2U) << "A's plan and B's, none after the cut";
}

TEST(MissionSitl, AnInspectionTheBatteryCannotFinishWaitsForTheNextSortie) {
  // The small pack of the test above: the first sortie inspects A, goes through the manhole and explores B, and
  // B's GVI flight would not leave the way home. With gvi_defer_factor the robot does not start it: it flies
  // home (gvi_deferred, no battery_reserve cut), and the second sortie inspects B in one flight.
  sim::Scenario s = load("two_rooms.yaml");
  s.battery.capacity_mah = 2500;
  const MissionConfig config = small_pack_config(MissionConfig{}.gvi_defer_factor);
  const Flown f = fly(s, config);
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, 2U);
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.collisions, 0U);
  EXPECT_GE(f.outcome.sorties, 2U);
  ASSERT_EQ(f.events.count("gvi_deferred"), 1U);
  EXPECT_EQ(f.outcome.gvi.deferred, 1U);
  EXPECT_EQ(f.outcome.gvi.cut, 0U);
  const auto& k = f.events.kinds;
  const auto deferred = std::find(k.begin(), k.end(), "gvi_deferred");
  // The deferring sortie ends at home; the next inspects the compartment without the battery cutting it.
  const auto sortie = std::find(deferred, k.end(), "sortie");
  ASSERT_NE(sortie, k.end());
  const auto plan = std::find(sortie, k.end(), "gvi_plan");
  const auto inspected = std::find(plan, k.end(), "inspected");
  ASSERT_NE(inspected, k.end());
  EXPECT_EQ(std::count(plan, inspected, "battery_reserve"), 0);
  EXPECT_EQ(std::count(k.begin(), k.end(), "inspected"), 2);
  EXPECT_EQ(std::count(deferred, sortie, "inspected"), 0) << "nothing inspected between the deferral and home";
  // The deferral's flight home is measured against its estimate too.
  EXPECT_EQ(std::count(deferred, sortie, "landed"), 1);
  EXPECT_GE(f.outcome.homing_flights_measured, 1U);
  EXPECT_GT(f.outcome.min_landing_battery_fraction, s.battery.reserve_fraction);
  EXPECT_LT(f.outcome.homing_max_overrun_s, config.homing_margin_s);
}

TEST(MissionSitl, AResidualPassTheBatteryCannotFinishIsSkippedAndTheCompartmentStaysInspected) {
  // Two passes per compartment and a 3300 mAh pack: A is flown in two passes; B's whole plan fits the battery, its
  // residual pass does not (gvi_residual_skipped). B counts as inspected, and the robot flies home with the
  // reserve intact: 1 sortie, 267.1 s. Without the rule (gvi_defer_factor 0, measured) the battery cut the
  // residual, B went back to unvisited and a second sortie planned it again: 2 sorties, 401.0 s.
  sim::Scenario s = load("two_rooms.yaml");
  s.battery.capacity_mah = 3300;
  MissionConfig config;
  config.max_battery_swaps = 6;
  config.gvi_passes = 2;
  const Flown f = fly(s, config);
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, 2U);
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.collisions, 0U);
  EXPECT_EQ(f.outcome.sorties, 1U);
  const auto& k = f.events.kinds;
  ASSERT_EQ(std::count(k.begin(), k.end(), "gvi_residual_skipped"), 1);
  EXPECT_EQ(f.outcome.gvi.residuals_skipped, 1U);
  EXPECT_EQ(f.outcome.gvi.deferred, 0U);
  const auto skipped = std::find(k.begin(), k.end(), "gvi_residual_skipped");
  // B's two plans (the whole one, flown, and the residual, not), then at once its inspection.
  EXPECT_EQ(std::count(k.begin(), skipped, "gvi_plan"), 4);
  ASSERT_NE(skipped + 1, k.end());
  EXPECT_EQ(*(skipped + 1), "inspected");
  EXPECT_EQ(std::count(k.begin(), k.end(), "inspected"), 2);
  EXPECT_EQ(std::count(k.begin(), k.end(), "battery_reserve"), 0);
  EXPECT_EQ(std::count(k.begin(), k.end(), "gvi_deferred"), 0);
}

TEST(MissionSitl, TheManholesExitPointKeepsClearOfAWebFrameBeyondIt) {
  // web_beyond: K2 is 2.6 m across, and a web frame's ring on its far wall stands 0.30 m beyond the nominal 1.75 m
  // exit point, on the manhole's axis. Fitted to the map (re-confirmed from the approach point, through the
  // opening), the exit comes closer to the wall; the way home starts from there. With the nominal distances the
  // exit point lies in the ring's reach, and the flight home back to it, with the yaw along its path, swings the
  // body's corner into the web. Flown at a held axis-aligned heading (MissionConfig::route_axis_heading, session
  // 21) it does not: each protection alone keeps this layout clear, so the fit is tested with the yaw along the path.
  const sim::Scenario s = load("web_beyond.yaml");
  MissionConfig along;
  along.route_axis_heading = false;
  const Flown fitted = fly(s, along);
  EXPECT_TRUE(fitted.outcome.completed) << fitted.outcome.reason;
  EXPECT_TRUE(fitted.outcome.returned_home);
  EXPECT_EQ(fitted.collisions, 0U);
  EXPECT_GE(fitted.events.count("traversal_axis_fitted"), 1U);
  ASSERT_EQ(fitted.outcome.passages.size(), 1U);
  const Passage& p = fitted.outcome.passages.front();
  ASSERT_GE(p.through.size(), 2U);
  const double exit_m = (p.through.back().position_enu - p.opening.centre_enu).dot(p.opening.normal_enu);
  EXPECT_LT(exit_m, MissionConfig{}.traversal.exit_distance_m - 0.04) << "the exit came towards the wall";
  const mission::TraversalParams& tp = MissionConfig{}.traversal;
  EXPECT_GE(exit_m, tp.robot.length_m + tp.check_ahead_m - 1e-9) << "no closer than a way back needs to settle";
  MissionConfig nominal = along;
  nominal.traversal_fit_axis = false;
  const Flown unfitted = fly(s, nominal);
  EXPECT_EQ(unfitted.events.count("traversal_axis_fitted"), 0U);
  EXPECT_GT(unfitted.collisions, 0U) << "the layout no longer tests the fit: its nominal exit is clear";
  // The nominal exit, and the way home from it at the held heading: clear.
  MissionConfig held;
  held.traversal_fit_axis = false;
  const Flown square_on = fly(s, held);
  EXPECT_TRUE(square_on.outcome.completed) << square_on.outcome.reason;
  EXPECT_EQ(square_on.collisions, 0U);
}

TEST(MissionSitl, ThePathGuardStopsAFlightTheMapSaysIsFreeShortOfAStructureItLost) {
  // thin_bulb (`ballast-sim random --seed 42`): in K4 the 0.1 m map loses 0.6 m of a ceiling longitudinal's bulb
  // (rays pass beside its lower edge and free the voxels), and the GVI plan puts a viewpoint 0.2 m up under it.
  // The LiDAR's returns show it: the path guard stops the flight short of it, the residual pass plans the rest on
  // what the map saw there, and the mission completes. Trusting the map, the robot flies into the bulb. Both with
  // the yaw along the routes (before session 21): at the held heading the mission flies another way, on which the
  // map keeps the bulb (585.1 s, no guard stop, no collision).
  const sim::Scenario s = load("thin_bulb.yaml");
  MissionConfig along;
  along.route_axis_heading = false;
  const Flown guarded = fly(s, along);
  EXPECT_TRUE(guarded.outcome.completed) << guarded.outcome.reason;
  EXPECT_EQ(guarded.collisions, 0U);
  EXPECT_GE(guarded.outcome.path_guard_stops, 1U);
  EXPECT_EQ(guarded.events.count("path_blocked"), guarded.outcome.path_guard_stops);
  MissionConfig trusting = along;
  trusting.path_guard = false;
  const Flown unguarded = fly(s, trusting);
  EXPECT_EQ(unguarded.outcome.path_guard_stops, 0U);
  EXPECT_GT(unguarded.collisions, 0U) << "the layout no longer tests the guard: its map keeps the bulb";
}

TEST(MissionSitl, ALargeOpeningNarrowerThanTheTransitClearanceIsFlownSlowlyThroughItsWindow) {
  // narrow_opening: a 1.24 m wide large opening. No manhole (too wide for the detector), and no window with the
  // transit clearance's 1.08 m in the 0.1 m map's free span; with less clearance there is one, flown slowly.
  const sim::Scenario s = load("narrow_opening.yaml");
  const Flown f = fly(s, MissionConfig{});
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, 2U);
  EXPECT_EQ(f.collisions, 0U);
  EXPECT_GE(f.events.count("open_window"), 1U);
  bool narrow = false;
  for (const std::string& j : f.events.windows) {
    const std::size_t at = j.find("\"clearance_m\":");
    ASSERT_NE(at, std::string::npos) << j;
    const double c = std::stod(j.substr(at + 14));
    EXPECT_GE(c, MissionConfig{}.window_min_clearance_m - 1e-9);
    narrow = narrow || c < MissionConfig{}.transit_clearance_m - 1e-9;
  }
  EXPECT_TRUE(narrow) << "the layout no longer tests the narrow window: a window with the full clearance was found";
  // With the full clearance only (as before session 18) the robot gives K2 up.
  MissionConfig full;
  full.window_min_clearance_m = full.transit_clearance_m;
  const Flown g = fly(s, full);
  EXPECT_FALSE(g.outcome.completed);
  EXPECT_EQ(g.outcome.compartments_inspected, 1U);
  EXPECT_EQ(g.outcome.compartments_unreachable, 1U);
}

TEST(MissionPriors, NeighboursWhosePriorsAreOffAsFarAsTheIssueAllowsStillShareAWall) {
  // `ballast-sim random --seed 38`: K1 (4.65 m long) and K2 (4.76 m) in a row, 0.02 m apart. K1's prior is 0.29 m
  // off towards −x and 10 % short, K2's 0.14 m off towards +x and 8 % short: their facing sides lie 0.87 m apart
  // (the robot inspected K1 and gave up K2 and K3 without looking at the wall between until session 17).
  const map::Aabb k1 = map::Aabb::from_center_size({2.325 - 0.29, 1.59 - 0.28, 1.315}, {4.65 * 0.9, 3.18 * 0.98, 2.63});
  const map::Aabb k2 =
      map::Aabb::from_center_size({7.05 + 0.14, 1.59 + 0.07, 1.315 + 0.09}, {4.76 * 0.92, 3.18 * 1.08, 2.63 * 1.05});
  EXPECT_NEAR(k2.min_m.x() - k1.max_m.x(), 0.87, 0.01);
  EXPECT_TRUE(priors_share_wall(k1, k2));
  EXPECT_TRUE(priors_share_wall(k2, k1));
  // The worst the issue allows either side of a 0.02 m wall between 5.5 m compartments: 0.3 m and 5 % each.
  const map::Aabb a = map::Aabb::from_center_size({2.75 - 0.3, 2.0, 1.5}, {5.5 * 0.9, 4.0, 3.0});
  const map::Aabb b = map::Aabb::from_center_size({8.27 + 0.3, 2.0, 1.5}, {5.5 * 0.9, 4.0, 3.0});
  EXPECT_NEAR(b.min_m.x() - a.max_m.x(), 1.17, 0.01);
  EXPECT_TRUE(priors_share_wall(a, b));
  // Not neighbours: a compartment (2.4 m, the narrowest a random layout makes) between them, or side by side
  // with less than the robot's 0.8 m of wall in common.
  const map::Aabb far = map::Aabb::from_center_size({5.5 + 0.02 + 2.4 + 0.02 + 2.75, 2.0, 1.5}, {5.5, 4.0, 3.0});
  EXPECT_FALSE(priors_share_wall(map::Aabb::from_center_size({2.75, 2.0, 1.5}, {5.5, 4.0, 3.0}), far));
  const map::Aabb corner = map::Aabb::from_center_size({8.27, 4.0 + 1.75 + 0.02, 1.5}, {5.5, 3.5, 3.0});
  EXPECT_FALSE(priors_share_wall(map::Aabb::from_center_size({2.75, 2.0, 1.5}, {5.5, 4.0, 3.0}), corner));
}

TEST(MissionSitl, TwoCompartmentsThroughALargeOpeningAreATransitBothWays) {
  // No manhole: the opening is 1.4 × 1.7 m, so the robot finds a free window in the shared wall and transits
  // through it (a string-pulled route would hug its edge), there and back home, under a 2.2 m height cap.
  const Flown f = fly(load("open_rooms.yaml"), MissionConfig{});
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, 2U);
  EXPECT_EQ(f.outcome.manholes_traversed, 0U);
  EXPECT_EQ(f.events.count("manhole_not_confirmed"), 0U);
  EXPECT_EQ(f.events.count("manhole_confirmed"), 0U);
  EXPECT_GE(f.events.count("open_window"), 1U);  // the opening's window, not a route hugging its edge
  ASSERT_EQ(f.outcome.passages.size(), 1U);
  EXPECT_TRUE(f.outcome.passages.front().open);
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.collisions, 0U);
  EXPECT_EQ(f.outcome.sorties, 1U);
  EXPECT_GE(f.true_coverage, 0.8);
  // The transits and the way home are flown square on to the axes, as the graph checked them (with the yaw along
  // the path this run's routes turned the body 0.785 rad off them, 45°; session 21).
  std::printf("[ routes ] %zu ticks in flight, at most %.3f rad off the axes\n", f.events.route_ticks_in_flight,
              f.events.route_max_off_axis_rad);
  EXPECT_GT(f.events.route_ticks_in_flight, 50U);
  EXPECT_LT(f.events.route_max_off_axis_rad, 0.12);
}

TEST(MissionSitl, AWalledOffCompartmentIsGivenUpWithAReasonAndTheRobotComesHome) {
  const Flown f = fly(load("walled_off.yaml"), MissionConfig{});
  EXPECT_FALSE(f.outcome.completed);
  EXPECT_EQ(f.outcome.compartments_inspected, 1U);
  EXPECT_EQ(f.outcome.compartments_unreachable, 1U);
  EXPECT_NE(f.outcome.reason.find("unreachable"), std::string::npos) << f.outcome.reason;
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.collisions, 0U);
  // The one wall into B looked at once (its viewing points all tried, nothing confirmed); the other attempts
  // (max_manhole_attempts, 3) find no neighbour's wall left to look from, and B is given up without flying.
  EXPECT_EQ(f.events.count("manhole_not_confirmed"), 1U);
  EXPECT_EQ(f.events.count("manhole_confirmed"), 0U);
  EXPECT_EQ(f.events.count("compartment_reopened"), 0U);
}

TEST(MissionSitl, ARobotTheMapPutsInCollisionStepsClearAndExplores) {
  // Started 0.2 m above the floor: the bare box's bottom (0.08 m) is in the floor plate's 0.1 m voxel, so every
  // planner refuses to start there (VE: "start in collision"). The runner steps up to where the turning box is
  // free and explores; without the step the compartment stalls unexplored.
  MissionConfig config;
  config.max_mission_seconds = 40.0;
  config.max_battery_swaps = 0;
  sim::Scenario s = load("walled_off.yaml");
  s.mission.start_position_m.z() = 0.2;
  const Flown f = fly(s, config);
  EXPECT_GE(f.events.count("step_clear"), 1U);
  EXPECT_GE(f.outcome.step_clears, 1U);
  EXPECT_EQ(f.events.count("step_clear_failed"), 0U);
  EXPECT_GE(f.events.count("explored"), 1U);
  EXPECT_EQ(f.events.count("explore_stalled"), 0U);
  EXPECT_EQ(f.collisions, 0U);
}

TEST(MissionSitl, AGviPlanThatReachesTooFewViewpointsIsTriedAgainFromTheCentre) {
  // The retry's mechanics, forced (share 0: every first plan counts as partial): the robot flies to the
  // compartment's centre, plans again, and flies the plan that covers more (back to the first start if that is
  // the first one) — A is still inspected, with no contact. In a mission it fires when most viewpoints are out of
  // reach (exp3 K3, 836 of 856, docs/mission.md).
  MissionConfig config;
  config.max_mission_seconds = 90.0;
  config.max_battery_swaps = 0;
  config.gvi_retry_unreachable_share = 0.0;
  const Flown f = fly(load("walled_off.yaml"), config);
  EXPECT_GE(f.events.count("gvi_plan_partial"), 1U);
  EXPECT_GE(f.events.count("gvi_plan"), 1U);
  EXPECT_EQ(f.events.count("gvi_plan_failed"), 0U);
  EXPECT_GE(f.events.count("inspected"), 1U);
  EXPECT_EQ(f.collisions, 0U);
  // Never (share 1): no retry.
  config.gvi_retry_unreachable_share = 1.0;
  config.max_mission_seconds = 20.0;
  const Flown g = fly(load("walled_off.yaml"), config);
  EXPECT_EQ(g.events.count("gvi_plan_partial"), 0U);
}

TEST(MissionSitl, ANewManholeBesideTheRobotIsPreferredToAKnownPassageManyHopsAway) {
  // Four compartments in a 2 × 2 grid, one battery too small for all: the first sortie finds K1 → K3 → K4 → K2
  // and the battery ends it in K2, whose inspection is left unfinished. From home in K1 the known way into K2
  // is three manholes round (K1 → K3 → K4 → K2); K1 shares a wall with K2, so the robot looks for that wall's
  // manhole instead (manhole_shortcut) — and flies home through it too. With the shortcut priced out
  // (new_manhole_cost_m huge) the same mission takes the long way round, both ways, and takes longer.
  MissionConfig config;
  config.max_battery_swaps = 3;
  sim::Scenario four = load("four_rooms.yaml");
  four.battery.capacity_mah = 4000;  // the default 5000 mAh pack has done it all in one sortie since session 21
  const Flown f = fly(four, config);
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, 4U);
  EXPECT_EQ(f.collisions, 0U);
  EXPECT_GE(f.outcome.sorties, 2U);
  EXPECT_GE(f.events.count("manhole_shortcut"), 1U);
  EXPECT_EQ(f.events.count("manhole_shortcut_failed"), 0U);
  EXPECT_EQ(f.outcome.manholes_traversed, 4U) << "K1-K3, K3-K4, K4-K2 and the shortcut K1-K2";

  config.new_manhole_cost_m = 1e6;
  const Flown g = fly(four, config);
  EXPECT_TRUE(g.outcome.completed) << g.outcome.reason;
  EXPECT_EQ(g.events.count("manhole_shortcut"), 0U);
  EXPECT_EQ(g.outcome.manholes_traversed, 3U);
  EXPECT_GT(g.events.count("manhole_flown"), f.events.count("manhole_flown"));
  EXPECT_LT(f.outcome.mission_time_ns, g.outcome.mission_time_ns);
}

TEST(MissionSitl, AKnownManholeFlightThatLeavesTheClearanceBudgetBacksOutTriesOnceMoreThenFliesItAsTheFirstTime) {
  // The way home through the manhole found on the way out, with a budget no known-axis flight can keep (a
  // margin larger than the 0.11 m a side the opening leaves): the monitor stops the known-manhole flight as
  // the robot enters the wall's zone, it backs out along the axis, tries once more at the first traversal's
  // speed, stops again, backs out — and then flies the manhole as the first time, re-detected from this side
  // (approach point, re-confirmation, alignment, the first traversal's own 0.03 m margin), and comes home.
  MissionConfig config;
  config.max_battery_swaps = 0;
  config.known_manhole_tracking_margin_m = 0.2;
  const Flown f = fly(load("two_rooms.yaml"), config);
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.outcome.manholes_traversed, 1U) << "one manhole, flown twice";
  EXPECT_EQ(f.events.count("known_manhole_aborted"), 2U);
  ASSERT_EQ(f.events.flown.size(), 1U);
  EXPECT_NE(f.events.flown[0].find("\"redetected\":true"), std::string::npos) << f.events.flown[0];
  EXPECT_EQ(f.events.count("flight_failed"), 0U);
  EXPECT_EQ(f.collisions, 0U);
}

/// The whole tank inspected: completed, every compartment inspected and none given up, `manholes` traversed,
/// home, no contact.
void expect_whole_tank(const Flown& f, std::size_t compartments, std::uint32_t manholes) {
  EXPECT_TRUE(f.outcome.completed) << f.outcome.reason;
  EXPECT_EQ(f.outcome.compartments_inspected, compartments);
  EXPECT_EQ(f.outcome.compartments_unreachable, 0U);
  EXPECT_EQ(f.outcome.manholes_traversed, manholes);
  EXPECT_TRUE(f.outcome.returned_home);
  EXPECT_EQ(f.collisions, 0U);
}

TEST(MissionSitl, AWallWithoutAManholeIsNotLookedAtAgainTheNextLookIsFromAnotherNeighbour) {
  // one_wall_shut: K2's only manhole is in its wall with K1. Reached by K1 → K3 → K4, the robot looks at K4's
  // wall with K2 first and finds nothing; the next look is from K1 (through the known manholes), where it finds
  // K2's manhole — K2 is inspected, not given up after three looks at the same plain wall.
  MissionConfig config;
  config.max_battery_swaps = 3;
  const Flown f = fly(load("one_wall_shut.yaml"), config);
  expect_whole_tank(f, 4, 3);
  EXPECT_EQ(f.events.count("manhole_not_confirmed"), 1U) << "K4's wall with K2, once";
}

TEST(MissionSitl, AWallRestoredFromACheckpointAsWithoutAManholeIsNotLookedAt) {
  // one_wall_shut again, resumed as it were with K4's wall into K2 already known to have no manhole (what the
  // checkpoint's walls_without_manhole carries): the robot looks for K2's manhole from K1 at once.
  MissionConfig config;
  config.max_battery_swaps = 3;
  const auto restore = [](MissionRunner& r, sitl::Harness&, Collect&) {
    const std::array<std::size_t, 2> out_of_range[] = {{3, 4}};
    EXPECT_FALSE(r.restore_walls_without_manhole(out_of_range));
    EXPECT_TRUE(r.walls_without_manhole().empty()) << "a refused restore changes nothing";
    const std::array<std::size_t, 2> k4_k2[] = {{3, 1}};
    EXPECT_TRUE(r.restore_walls_without_manhole(k4_k2));
  };
  const Flown f = fly(load("one_wall_shut.yaml"), config, fast_options(), restore);
  expect_whole_tank(f, 4, 3);
  EXPECT_EQ(f.events.count("manhole_not_confirmed"), 0U) << "K4's wall with K2 is not looked at";
}

TEST(MissionSitl, ACompartmentGivenUpFromOneSideIsTakenUpAgainWhenTheRobotReachesANewNeighbourOfIt) {
  // late_neighbour: K3's only manhole is into K4. From K1 (K3's only visited neighbour at first) the robot finds
  // no manhole and gives K3 up; on reaching K4 by K1 → K2 → K4 it reopens K3 and finds the manhole from there.
  MissionConfig config;
  config.max_battery_swaps = 3;
  const Flown f = fly(load("late_neighbour.yaml"), config);
  expect_whole_tank(f, 4, 3);
  EXPECT_EQ(f.events.count("manhole_not_confirmed"), 1U) << "K1's wall with K3, once";
  EXPECT_EQ(f.events.count("compartment_reopened"), 1U) << "K3, on reaching K4";
}

TEST(MissionSitl, ACompartmentReopenedOnceIsReopenedAgainWhenItsNewNeighbourIsReachedAgain) {
  // late_neighbour with a 3150 mAh pack: K3 is reopened on reaching K4, but K4's GVI flight no longer fits the
  // sortie (gvi_deferred), so K4 goes back to unvisited. The next sortie tries K3 first, finds no visited
  // compartment with a wall into it not looked at, and gives it up again; on reaching K4 once more the robot
  // reopens it again and finds its manhole from there. Reopening once per run left K3 unreachable (random layout
  // seed 60's K4, behind a large opening from K5 only, in session 18's sweep).
  sim::Scenario s = load("late_neighbour.yaml");
  s.battery.capacity_mah = 3150;
  MissionConfig config;
  config.max_battery_swaps = 3;
  const Flown f = fly(s, config);
  expect_whole_tank(f, 4, 3);
  EXPECT_GE(f.events.count("gvi_deferred"), 1U);
  EXPECT_EQ(f.events.count("compartment_reopened"), 2U) << "K3, on reaching K4 each time";
}

TEST(MissionSitl, AnInspectionThatWouldNotFitIsLeftForTheNextSortieBeforeTheRobotFliesThere) {
  // four_rooms on a 3000 mAh pack: the first sortie inspects K1 and K3. K4's GVI flight, predicted before the
  // robot goes there from the flights so far (their fewest predicted seconds per m² of prior × K4's prior surface ×
  // gvi_defer_factor), and the way home do not fit the battery, so the robot flies home from K3 (gvi_deferred,
  // before_leaving) rather than through the manhole into K4 to explore it, plan it and defer it there. Without
  // the rule it does just that (measured: the first sortie lands at 256.0 s against 226.0 s, and the mission takes
  // 475.5 s against 465.1 s).
  sim::Scenario s = load("four_rooms.yaml");
  s.battery.capacity_mah = 3000;
  MissionConfig config;
  config.max_battery_swaps = 3;
  const Flown f = fly(s, config);
  expect_whole_tank(f, 4, 3);
  EXPECT_EQ(f.outcome.sorties, 2U);
  EXPECT_EQ(f.outcome.gvi.cut, 0U);
  ASSERT_EQ(f.events.deferrals.size(), 1U);
  EXPECT_EQ(f.outcome.gvi.deferred, 1U);
  const std::string& d = f.events.deferrals.front();
  EXPECT_NE(d.find("\"before_leaving\":true"), std::string::npos) << d;
  const double flight_s = json_number(d, "flight_s");
  EXPECT_GT(flight_s + json_number(d, "hops_s") + json_number(d, "time_home_s") + json_number(d, "margin_s"),
            json_number(d, "usable_s"))
      << d;
  EXPECT_NE(d.find("\"compartment\":\"K4\""), std::string::npos) << d;
  // Home at once: nothing explored or inspected between the deferral and the landing.
  const auto& k = f.events.kinds;
  const auto deferred = std::find(k.begin(), k.end(), "gvi_deferred");
  const auto landed = std::find(deferred, k.end(), "landed");
  ASSERT_NE(landed, k.end());
  EXPECT_EQ(std::count(deferred, landed, "explored"), 0);
  EXPECT_EQ(std::count(deferred, landed, "manhole_traversed"), 0) << "no new manhole flown, into K4 or any other";
  EXPECT_EQ(std::count(deferred, landed, "inspected"), 0);
  EXPECT_EQ(std::count(k.begin(), deferred, "inspected"), 2);
  EXPECT_EQ(std::count(k.begin(), deferred, "explored"), 2) << "K4 not flown into";
  // The next sortie inspects it in one flight, which the prediction covered.
  std::size_t flights = 0;
  for (const std::string& g : f.events.gvi_flights) {
    if (g.find("\"compartment\":\"K4\"") == std::string::npos) continue;
    ++flights;
    EXPECT_NE(g.find("\"whole\":true"), std::string::npos) << g;
    EXPECT_LE(json_number(g, "flown_s"), flight_s) << g;
  }
  EXPECT_EQ(flights, 1U) << "K4's GVI flights";

  config.gvi_defer_before_leaving = false;
  const Flown g = fly(s, config);
  EXPECT_TRUE(g.outcome.completed) << g.outcome.reason;
  EXPECT_EQ(g.outcome.compartments_inspected, 4U);
  EXPECT_TRUE(g.outcome.returned_home);
  EXPECT_EQ(g.collisions, 0U);
  ASSERT_EQ(g.events.deferrals.size(), 1U);
  EXPECT_EQ(g.events.deferrals.front().find("before_leaving"), std::string::npos) << g.events.deferrals.front();
  EXPECT_NE(g.events.deferrals.front().find("\"compartment\":\"K4\""), std::string::npos) << g.events.deferrals.front();
  const auto& gk = g.events.kinds;
  EXPECT_EQ(std::count(gk.begin(), std::find(gk.begin(), gk.end(), "gvi_deferred"), "explored"), 3);
  EXPECT_LT(f.outcome.mission_time_ns, g.outcome.mission_time_ns);
}

TEST(MissionSitl, PriorsOffByThreeTenthsOfAMetreAndTenPercentStillGiveTheWholeTankInspected) {
  // off_blueprint: every prior off by a fixed 0.2–0.3 m and 10 % (mission.blueprint_errors, issue 8's bound):
  // walls, viewing points and GVI boxes start from the wrong drawing; the LiDAR's map has to put them right.
  MissionConfig config;
  config.max_battery_swaps = 3;
  const Flown f = fly(load("off_blueprint.yaml"), config);
  expect_whole_tank(f, 4, 3);
  // Each manhole found from the first wall looked at; only the wall without one (K2-K4), if looked at, fails.
  EXPECT_LE(f.events.count("manhole_not_confirmed"), 1U);
  EXPECT_EQ(f.events.count("traversal_aborted"), 0U);
  EXPECT_GT(f.true_coverage, 0.80);  // 0.854 with the tests' coarse map and LiDAR (94.8 % with the program's)
}

TEST(MissionSitl, ABadMissionConfigIsRefusedNamingTheField) {
  auto h = sitl::Harness::create(load("two_rooms.yaml"), fast_options());
  ASSERT_TRUE(h.ok()) << h.error().message;
  Collect events;
  auto refused = [&](const MissionConfig& config, const char* field) {
    auto runner = MissionRunner::create(**h, config, &events);
    ASSERT_FALSE(runner.ok()) << field;
    EXPECT_NE(runner.error().message.find(field), std::string::npos) << runner.error().message;
  };
  MissionConfig c;
  c.route_turn_at_rest_rad = std::numeric_limits<double>::quiet_NaN();
  refused(c, "route_turn_at_rest_rad");
  c = MissionConfig{};
  c.route_turn_at_rest_rad = -0.1;
  refused(c, "route_turn_at_rest_rad");
  c = MissionConfig{};
  c.window_slow_speed_mps = 0.0;
  refused(c, "window_slow_speed_mps");
  c = MissionConfig{};
  c.global.bare_link_reach_m = -1.0;
  refused(c, "bare_link_reach_m");
  EXPECT_TRUE(MissionRunner::create(**h, MissionConfig{}, &events).ok());
}

TEST(MissionSitl, SameSeedSameTrajectory) {
  // 40 s of the walled-off mission (explore, the start of the inspection, home) twice, then with another
  // seed: the digest covers the ground-truth pose of every guidance tick.
  MissionConfig config;
  config.max_mission_seconds = 40.0;
  config.max_battery_swaps = 0;
  sim::Scenario s = load("walled_off.yaml");
  const Flown a = fly(s, config);
  const Flown b = fly(s, config);
  EXPECT_EQ(a.digest, b.digest);
  s.seed += 1;
  const Flown c = fly(s, config);
  EXPECT_NE(a.digest, c.digest);
}

}  // namespace
}  // namespace ballast::autonomy
