#pragma once
// The mission, flown on the lockstep SITL stack (issue 8; DESIGN §1; docs/mission.md): the mode machine
// (mission/modes) decides *what* to do, this runner does it with the planners on the robot's own map —
//
//   explore           VE iterations (mission/explore) in the compartment's blueprint box until "explored"
//   inspect           GVI (mission/inspect, the paper's Algorithm 1) on the map, flown; a second, small pass
//                     plans only what the camera has not yet seen
//   next compartment  the closest unvisited one: by global-graph distance when mapped free space leads there
//                     (large openings), else by the compartment-level route through the manholes already
//                     traversed plus the straight distance across the shared wall
//   transit           a global-graph route into the next compartment's box
//   manhole approach  to a viewing point 1.75 m in front of the wall the blueprint puts between the two
//                     compartments; the LiDAR scans feed the manhole detector and tracker until an opening the
//                     robot fits through is confirmed (a second viewing point along the wall if not)
//   manhole traverse  approach point → re-confirm → align → a straight, slow, centred path through, with the
//                     clearance budget checked on every guidance tick (abort = back out)
//   return home       compartment by compartment through the traversed manholes, then the global graph home
//   land              descend at home
// A battery at its reserve (the VE homing estimate: time home + margin > remaining endurance) preempts into
// return home; with battery swaps allowed the robot lands, the pack is swapped and a new sortie flies back
// to the work that is left.
//
// Everything that happens is reported to a MissionObserver (the program writes it to events.jsonl,
// path.csv and the progress line). Deterministic: same scenario, seed and configuration → same trajectory.
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/explore/global_graph.hpp"
#include "mission/explore/volumetric_explorer.hpp"
#include "mission/guidance/path.hpp"
#include "mission/guidance/path_guard.hpp"
#include "mission/inspect/gvi_planner.hpp"
#include "mission/manhole/manhole_detector.hpp"
#include "mission/manhole/manhole_tracker.hpp"
#include "mission/manhole/traversal.hpp"
#include "mission/modes/mission_modes.hpp"
#include "sitl/harness.hpp"

namespace ballast::autonomy {

struct MissionConfig {
  mission::VeConfig ve;
  std::uint32_t ve_max_iterations = 40;       ///< per compartment
  double ve_max_seconds = 120.0;              ///< simulated time per compartment for VE
  double ve_flight_timeout_s = 30.0;          ///< per VE path
  std::uint32_t ve_max_no_sample_hovers = 3;  ///< hovers (0.5 s) when VE finds no feasible sample
  /// Γ_VE,min (m³) of VE in a compartment until it has judged it once, a path or explored (its first look
  /// inside, once per run; a later sortie's return to a compartment explored before keeps ve.min_gain_m3);
  /// < 0 = ve.min_gain_m3.
  /// A compartment its neighbours' scans have mostly mapped through the manholes can look explored on entry
  /// while its webs and bays still hide part of its surface, and GVI then plans on that map: sim18 K11 showed
  /// 0.092 m³ on entry (Γ_VE,min 0.1), was planned on 20186 coverable voxels (its neighbours on 23000–25000)
  /// and reached 87.6 % (the others 92.7–95.6 %); K18 showed 0.087 m³. One VE flight from inside (≈ 2.5 s)
  /// maps it: K11 92.3 %. Since ve.min_gain_m3 is 0.05 sim18 flies the same without it: a guard for a compartment
  /// that shows less on entry.
  double ve_first_look_min_gain_m3 = 0.02;

  /// Robot, camera, δ_max, the cap and the speed come from the harness; then, unless `gvi_as_given`,
  /// mission::with_mission_settings() (docs/planning.md, GVI "Parameters").
  mission::GviConfig gvi;
  bool gvi_as_given = false;
  std::uint32_t gvi_gain_pixel_step = 12;  ///< the planner's camera rays: one per N px (coverage uses 8)
  /// Plan → fly passes per compartment (later passes plan only the residual). One: a second pass buys ≈ 1
  /// point of coverage for 40–60 % more flight (docs/planning.md, GVI trade-off table).
  std::uint32_t gvi_passes = 1;
  std::uint32_t gvi_min_residual_voxels = 20;  ///< a later pass only when its plan covers at least this
  /// true: a GVI flight the battery cut is resumed by the next sortie where it was cut — the rest of the same path,
  /// from the start of the leg it was on (event gvi_resumed), in the stretches still free for the planner's box on
  /// the map as it is then; a segment that is no longer free is flown round on the global graph. false, or where
  /// none of it is free: the compartment's next plan counts seen as a later pass does (gvi_residual_seen_rule) and
  /// is not flown below gvi_min_residual_voxels. Without either, the plan after a cut was a first pass again:
  /// sim18 (a session-22 scratch run with deferral off) re-flew 48 s of K13 after a cut 4 s before the end of its
  /// 135 s flight.
  bool gvi_resume_cut_flights = true;
  /// What a later pass counts as seen (GviConfig::gain_seen_rule). kSurface, as λ_C: after a flight the residual
  /// is mostly the back layer of plates whose front voxel the LiDAR freed after the camera saw it; planned by their
  /// own marks, sim18 K1's second pass (bench, 0.05 m) took 42 viewpoints and 87.6 s for +1.12 points of true
  /// coverage and saw 390 of the 1951 voxels it planned for; counted as λ_C does, 21 viewpoints and 52.9 s for +0.97
  /// (exp3 K1: 62 → 32 viewpoints, 106.4 → 73.1 s, +1.52 → +1.13 points).
  map::SeenRule gvi_residual_seen_rule = map::SeenRule::kSurface;
  double gvi_flight_timeout_s = 600.0;
  /// Guidance's corner arcs on GVI flights (GuidanceConfig::corner_blend_m / corner_blend_tolerance_m /
  /// max_lateral_accel_mps2). Measured with `ballast-bench gvi_flight` at 0.1 m (docs/planning.md, "Corner
  /// arcs"): 16–31 % less GVI flight for 0.1–1.1 points of coverage in sim18 K1, exp1 K2, exp2 K2, and no closer
  /// approach. 0 = sharp.
  double gvi_corner_blend_m = 0.3;
  double gvi_corner_blend_tolerance_m = 0.04;
  /// Corner arcs on every other flight (VE, transit, the way home; a manhole's straight traversal has no corner
  /// to round; flight_guidance()): GuidanceConfig::corner_blend_m / corner_blend_tolerance_m at guidance's own
  /// lateral limit, the arcs at their speed in space. 0 = sharp. Why (session 10): guidance's sharp corners are
  /// overshot — a climbing 47° corner of a VE path in sim18's K15 by 0.12 m at 0.61 m/s, past the 0.075 m its
  /// turning box kept, into a wall longitudinal; on arcs the same route is flown within 0.063 m (test
  /// mission.MissionGuidance.AClimbingCornerOfAVePathIsFlownWithinThePlannersMargin). An arc stays within the
  /// tolerance of its corner, inside the turn, where the planner's boxes along both segments already cleared.
  double corner_blend_m = 0.3;
  double corner_blend_tolerance_m = 0.04;
  /// A first plan that leaves at least this share of the viewpoints unreachable from where the robot stands is
  /// tried again from the compartment's centre (event gvi_plan_partial; the plan covering more is flown). 1 = never;
  /// 0 = always (tests).
  double gvi_retry_unreachable_share = 0.5;
  /// GuidanceConfig::max_lateral_accel_mps2 on GVI flights (the arcs' speed). Session 7 kept it at 1: at 2, with
  /// the arcs' speed steps of the time, a sim18 run touched a web frame. With the arcs at their speed in space
  /// (session 10, docs/mission.md) 2 flies each of sim18 and exp1–exp3 4–7 % faster than session 9's build, with
  /// every closest approach ≥ 0.052 m.
  double gvi_lateral_accel_mps2 = 2.0;
  /// V_C for GVI keeps the floor band's voxels with structure standing on them (map::SurfaceFilter::keep_risers):
  /// the floor plate is not inspected (mission.inspect_floor false), the roots of the floor's longitudinals, webs and
  /// brackets are. Session 13, one pass of K1 each: sim18 94.25 → 94.74 %, exp1 88.49 → 91.19 %, exp3 90.10 →
  /// 91.03 %, for 2–11 s more flight (docs/planning.md).
  bool gvi_keep_risers = true;
  /// GuidanceConfig::max_accel_mps2 on GVI flights: the reference's acceleration and braking along the path
  /// (fed forward). A GVI leg is ≈ 0.7 m between corners, so it never reaches cruise speed and this, not the
  /// speed, sets most of the flight's time. 0 = guidance's own (1 m/s²). At 2 alone it was refused twice: a GVI
  /// flight touched a web frame (session 7), and GVI flights passed 0.025 m (exp1) and 0.037 m (exp2) from
  /// stiffeners with the bench's largest cross-track 0.101 → 0.138 m (session 10). Adopted in session 15 with the
  /// two fields below, which hold the vehicle closer to its path than 1 m/s² without them did (docs/mission.md,
  /// session 15): the five missions 3–9 % shorter, every closest approach in GVI 0.065–0.096 m (0.041–0.069 m
  /// before).
  double gvi_max_accel_mps2 = 2.0;
  /// GuidanceConfig::cross_track_gain_per_s on GVI flights (the vehicle's offset across the path fed forward as
  /// velocity back onto it; as on the manholes' through paths). 0 = off. sim18 K1 at 2 m/s²
  /// (the gvi_flight bench): the largest offset across 0.078 → 0.061 m. The same HIL caveat as
  /// traverse_cross_track_gain_per_s.
  double gvi_cross_track_gain_per_s = 2.0;
  /// GuidanceConfig::stop_accel_mps2 on GVI flights: braking into a stop at no more than this. 0 = at the GVI
  /// flights' max_accel. A GVI path's stops are where a turn is made in place, often with the turning box as close to a
  /// wall as its margin allows; braked at 2 m/s² the vehicle ran 0.03 m past one and its corner passed 0.024 m
  /// from the plate (odd_tank, session 15; 0.073 m closest in GVI with this at 1).
  double gvi_stop_accel_mps2 = 1.0;
  /// GuidanceConfig::max_lag_m on GVI flights: the reference moves on no further than this ahead of the vehicle
  /// along the path, so a vehicle trailing it does not cut inside the tour's corner arcs. 0 = off (measured: it
  /// takes the lag out of guidance's tracking error but not the vehicle's distance from its path).
  double gvi_max_lag_m = 0.0;
  /// GuidanceConfig::arc_speed_in_space on GVI flights. false: session 8's arcs (the speed fed forward steps down
  /// by k where an arc begins), which the vehicle overshoots. With true the GVI flights run half as far beside
  /// their paths (docs/planning.md, "Arc speed in space"); adopted in session 10 with arcs on VE's corners too.
  bool gvi_arc_speed_in_space = true;
  /// > 0: a compartment's GVI flight is not started when its predicted flight (GviStats::reference_flight_s,
  /// guidance's own time for the path: sim18's flights took 0.98–1.02× it) × this and then the way home do not fit
  /// the battery, and this sortie has inspected a compartment already: the robot flies home (event gvi_deferred)
  /// and the next sortie inspects the compartment whole, instead of a partial flight now and a residual plan later
  /// that together fly longer than one whole plan. 0 = off (the battery cuts the flight when it must). Measured
  /// (session 8, on the tour model × 1.3 then): sim18 3925.1 → 3679.8 s at 0.05 m, 3888.5 → 3707.5 s at 0.1 m
  /// (7 flights deferred), coverage ±0.1 point. Until session 23 the tour model (VisitOrder::flight_model_s) × 1.3:
  /// the flights took 1.16–1.23× that model, more where a path turns more (docs/planning.md, "What a GVI flight's
  /// time is").
  double gvi_defer_factor = 1.1;
  /// With gvi_defer_factor > 0: before leaving for a compartment (a transit, a manhole approach) with no GVI flight
  /// of its own yet, whose prior's centre is no closer to home than the robot is, in a sortie that has inspected
  /// one: the robot flies home from where it is (event gvi_deferred, `before_leaving`) when the compartment's
  /// flight — this run's fewest predicted seconds per m² of prior surface of a whole plan flown whole (not a
  /// residual, not a partial plan) × its prior's surface × gvi_defer_factor — and, for each manhole on the way there
  /// (the new one looked for, a known route's), the quickest manhole flown again in this run each way (with
  /// homing_measured_hop_margin_s; none before one is measured), then the way home from here, would not fit the
  /// battery; where the robot would otherwise fly in, explore, plan and defer it there (session 23's sim18: 16–22 s in,
  /// 24–69 s home from there; session 24: sim18 3335.1 s against 3482.1 s).
  bool gvi_defer_before_leaving = true;

  mission::GlobalGraphConfig global;
  /// true: the global graph's routes (transit, the way home, back into a compartment, through a large opening, to
  /// a manhole's approach) are flown at the axis-aligned heading nearest the body's (mission::hold_heading), turned
  /// to at rest first where the turning box is free. The graph checks its links with the axis-aligned robot box: with
  /// the yaw along the path the body at 45° keeps 0.02 m of that box's 0.1 m margin, and an exp3 run (a scratch
  /// GVI variant, session 20) passed a web frame at 0.016 m on its way home, the body 41–49° off both axes. VE and
  /// GVI paths keep their own headings (they are checked with map::turning_box). false: the yaw along the path
  /// (before session 21; a measure).
  bool route_axis_heading = true;
  /// rad, ≥ 0: with route_axis_heading, a body further than this off the route's heading turns to it at rest
  /// before the route (≈ 1 s for 45°); within it, on the first leg (0.1 rad: 0.02 m of the corner's reach).
  double route_turn_at_rest_rad = 0.1;
  double transit_timeout_s = 120.0;
  double step_clear_max_m = 0.3;      ///< farthest a step clear moves the robot (the turning box's margin and more)
  double transit_clearance_m = 0.25;  ///< around the robot box along a transit route (else: a manhole approach)
  /// m, ≤ transit_clearance_m: a large opening's window is looked for with transit_clearance_m first, then with
  /// 0.05 m less at a time down to this, and one found with less than transit_clearance_m is flown through at
  /// `window_slow_speed_mps`. An opening a little wider than the robot box with the full clearance (1.08 m for the
  /// RMF-Owl) but narrower than the manhole detector's size window (1.2 m) was passed by neither: random layout
  /// seed 46's 1.24 m opening, whose free span the 0.1 m map makes 1.1 m.
  double window_min_clearance_m = 0.1;
  double window_slow_speed_mps = 0.5;  ///< > 0: through a window found with less than transit_clearance_m

  mission::ManholeDetectorParams detector;
  mission::ManholeTrackerParams tracker;
  mission::TraversalParams traversal;
  /// Guidance's cross_track_gain_per_s on a manhole's through path and the back-out from it (first time and
  /// known axis); every other flight keeps guidance's own (0). odd_tank (0.5 m manholes, 0.025 m budget a side),
  /// session 14: 0 → 1 → 2 /s, traversal aborts 4 → 1 → 0, the flights' largest offset across 0.033 → 0.027 →
  /// 0.021 m on average. With PX4's default MPC_XY_P 0.95 and MPC_XY_VEL_P_ACC 1.8 the loop across is then damped
  /// at ζ ≈ 0.4 (0.6 alone): check it in the hardware-in-the-loop tests before flying the board with it.
  double traverse_cross_track_gain_per_s = 2.0;
  double view_distance_m = 1.75;  ///< viewing point in front of the expected wall
  double view_height_m = 1.2;     ///< above the compartment's prior floor (capped)
  double detect_seconds = 2.0;    ///< hover per viewing point while the detector confirms
  std::uint32_t view_points = 3;  ///< viewing points tried per approach (centre, then ±1 m along the wall)
  /// m (route metres, as passage costs are counted): what finding and first flying a manhole costs beyond a
  /// known passage's hop (viewing point, detection, re-confirmation, alignment: ≈ 20 s against a known hop's
  /// ≈ 14 s in sim18). A known passage into the next compartment is taken only when the known route is not
  /// longer than a new manhole from a visited neighbour by more than this; else the new one is looked for (and
  /// the known passage flown if it is not confirmed).
  double new_manhole_cost_m = 10.0;
  double traverse_timeout_s = 60.0;
  /// true: the first traversal's approach and exit points come as close to the wall as the map needs
  /// (fit_traversal_axis; the known passage keeps them). false: traversal.approach_distance_m and exit_distance_m
  /// whatever stands there (before session 17; a measure) — in web_beyond the exit point lay in a web frame's ring
  /// and the way home back through the manhole, from that point, touched it.
  bool traversal_fit_axis = true;
  /// true: every flight but a manhole traversal and the landing is stopped where the path ahead, swept with the
  /// bare body box, holds the LiDAR's returns (mission::check_path_ahead, docs/mission.md "The path guard"); the
  /// body's size comes from the vehicle. false: flights trust the map (before session 18; a measure).
  bool path_guard = true;
  mission::PathGuardConfig path_guard_config;
  /// m/s; > 0: speed through a manhole already flown (an earlier sortie's, or the way home), in place of the
  /// traversal's through_speed_mps (0.4; 0 = that). The first traversal re-detected and centred the opening;
  /// flown again, its axis is known. Measured on sim18 at 0.1 m (docs/mission.md): closest approach in the modes
  /// that fly known manholes (approach, traverse, return home) 0.049 m at 0.3 m/s, 0.057 at 0.6, 0.050 at 0.8
  /// (the detected axis's offset, not the speed, sets it); the mission 4240 → 3904 s at 0.6, 3837 s at 0.8.
  double known_manhole_speed_mps = 0.6;
  /// m; ≥ 0: the clearance budget's margin on known-manhole flights (else traversal.tracking_margin_m, 0.03).
  /// Leaving the budget in the wall's zone stops the flight: the robot backs out along the axis
  /// (known_manhole_aborted) and tries once more at the first traversal's speed.
  double known_manhole_tracking_margin_m = -1.0;
  /// m: a known manhole whose lateral budget (half of its width less the robot's, less the first traversal's
  /// tracking margin, traversal.tracking_margin_m) is
  /// below this is flown as the first time (traverse_detected: re-detected from this side, slow and centred)
  /// instead of along its known axis. Why: a 0.5 m manhole leaves 0.06 m a side, a 0.027 m budget, which the
  /// known-axis flight left twice at 0.3–0.6 m/s in a tank of our own (odd_tank, session 10) and passed the rim
  /// at 0.032 m; a 0.6 m one leaves a 0.08 m budget.
  double known_manhole_min_budget_m = 0.04;
  /// Attempts at a known manhole flown as the first time (each one that leaves the clearance budget backs out
  /// first), as the mode machine allows a new manhole (max_manhole_attempts). A 0.5 m manhole's 0.027 m budget
  /// is near the vehicle's own wander (≈ 0.03 m in the sim's disturbance): one attempt alone failed in odd_tank.
  std::uint32_t known_manhole_first_time_attempts = 3;
  /// On the way home (return home): after those, up to this many more, each only while the battery above half its
  /// reserve still covers the way home from there (homing_estimate). The known passages are the way home, and a robot
  /// left in front of a manhole it failed is stranded: odd_tank (session 13) failed its 0.5 m manhole three times at
  /// the reserve, 0.027–0.030 m off the axis against a 0.025 m budget, and ended not home with a third of the pack
  /// left.
  std::uint32_t return_home_extra_attempts = 5;

  std::uint32_t max_battery_swaps = 24;  ///< sorties after the first (0 = one sortie); one that moves no
                                         ///< compartment on ends the mission
  double homing_margin_s = 45.0;         ///< kept in hand when comparing time home with remaining endurance
  /// s per passage on the way home, added to the margin: 8 for a hop not flown as a known passage yet (its time
  /// is estimated from the compartments' distance), this for one whose flight was measured.
  double homing_measured_hop_margin_s = 2.0;
  double land_height_m = 0.35;          ///< body centre above the prior floor when landed
  double max_mission_seconds = 7200.0;  ///< simulated time limit: beyond it the mission returns home
};

/// The guidance the mission flies every path but GVI's with (VE, transit, manhole approach and traversal, the way
/// home): `base` (the harness's: the scenario's speed) with MissionConfig's corner arcs.
mission::GuidanceConfig flight_guidance(mission::GuidanceConfig base, const MissionConfig& c);
/// The guidance GVI flights are flown with: `base` with the corner arcs, the lateral and along-path acceleration,
/// the lag limit and the arc speed mode of the mission's GVI settings. The planner's order refinement models the same.
mission::GuidanceConfig gvi_guidance(mission::GuidanceConfig base, const MissionConfig& c);

/// Whether a known manhole flown as the first time gets attempt number `made` + 1 (`made` made already): always within
/// known_manhole_first_time_attempts; on the way home up to return_home_extra_attempts more, each only while the
/// battery above half its reserve (`usable_s` above the reserve + `half_reserve_s`, hover seconds) still covers the
/// way home from here (`time_home_s`; +inf without a route).
[[nodiscard]] bool another_first_time_attempt(const MissionConfig& c, std::uint32_t made, bool homeward,
                                              double usable_s, double half_reserve_s, double time_home_s);

/// Everything the observer may be told, in order.
struct MissionEvent {
  TimeNs stamp_ns = 0;
  std::string kind;    ///< "transition", "explored", "inspected", "manhole_confirmed", ...
  std::string detail;  ///< human-readable
  std::string json;    ///< extra fields, a JSON object body without braces ("\"a\":1,\"b\":2") or empty
};

struct MissionProgress {
  TimeNs sim_ns = 0;
  std::size_t compartments_total = 0;
  std::size_t compartments_inspected = 0;
  std::int32_t compartment = -1;
  mission::Mode mode = mission::Mode::kIdle;
  double battery_fraction = 1.0;
  std::uint32_t sortie = 1;
};

class MissionObserver {
 public:
  virtual ~MissionObserver() = default;
  virtual void on_event(const MissionEvent& event) = 0;
  /// Every guidance tick, with the ground-truth pose and the current mode.
  virtual void on_tick(TimeNs now_ns, const Pose& true_pose, mission::Mode mode, std::int32_t compartment) = 0;
  virtual void on_progress(const MissionProgress& progress) = 0;
};

/// m: how far apart two blueprint boxes' facing sides may be and still share a wall: a wall's thickness plus
/// each prior's error as issue 8 allows it (0.3 m off and 10 % short: up to 0.3 + 0.05 × 5.5 m a side, 1.15 m
/// for two). 0.8 m until session 17: a random layout's K1 and K2, priors 0.29 m and 10 % off, lay 0.87 m apart
/// and the robot never looked for the manhole between them. A grid's non-neighbours are a compartment apart.
inline constexpr double kPriorsWallGapM = 1.25;

/// Whether blueprint boxes `a` and `b` are neighbours sharing a wall: along one horizontal axis their facing
/// sides are within kPriorsWallGapM of each other, and along the other they overlap by more than the robot needs
/// (0.8 m, and 0.5 m in height). The blueprint's list of connections is not used: whether and where a wall has a
/// manhole is for the LiDAR.
bool priors_share_wall(const map::Aabb& a, const map::Aabb& b);

/// A manhole flown through: the opening and the straight path, kept for the way back.
struct Passage {
  std::size_t from = 0;
  std::size_t to = 0;
  mission::OpeningCandidate opening;
  std::vector<mission::TraversalWaypoint> through;  ///< from → to
  bool open = false;  ///< a large opening flown as a transit (no opening, no through path)
  /// s: the longest flight measured for this hop as a known passage (from wherever the robot was in the
  /// compartment before it to the end of the through path); 0 = not flown as known yet. The way home is
  /// estimated from these (kept in the checkpoint).
  double flown_s = 0.0;
};

/// What a run's GVI flights came to (events gvi_flown, gvi_resumed, gvi_deferred, gvi_residual_skipped).
struct GviFlightTally {
  std::uint32_t flown = 0;              ///< GVI flights started (each stretch of a resumed rest counts)
  std::uint32_t whole = 0;              ///< ... that flew their whole path
  std::uint32_t cut = 0;                ///< ... that the battery cut
  std::uint32_t resumed = 0;            ///< rests of cut flights taken up by a later sortie
  std::uint32_t deferred = 0;           ///< first flights not started for the battery (the next sortie flew them)
  std::uint32_t residuals_skipped = 0;  ///< residual passes not flown for the battery
  /// Of the whole flights with a prediction (GviStats::reference_flight_s): how many, and the largest amount by
  /// which one took longer than predicted (s; < 0: every one was shorter; NaN: none). The deferral's margin
  /// (gvi_defer_factor) is there for this.
  std::uint32_t predicted = 0;
  double max_over_prediction_s = std::numeric_limits<double>::quiet_NaN();
};

struct MissionOutcome {
  bool completed = false;  ///< every compartment inspected (or given up as unreachable) and landed at home
  std::string reason;      ///< why it ended
  std::size_t compartments_total = 0;
  std::size_t compartments_inspected = 0;
  std::size_t compartments_unreachable = 0;
  std::size_t compartments_inspection_failed = 0;  ///< explored, but no inspection path planned or flown
  std::uint32_t manholes_traversed = 0;
  std::uint32_t traversal_aborts = 0;
  std::uint32_t step_clears = 0;       ///< moves out of a spot where the map put the robot's turning box in collision
  std::uint32_t path_guard_stops = 0;  ///< flights stopped by the path guard (returns in the body's way ahead)
  bool returned_home = false;
  double home_error_m = 0.0;
  std::uint32_t sorties = 1;
  TimeNs mission_time_ns = 0;  ///< simulated flight time (sum over sorties)
  /// The lowest share of the pack left at a landing at home (this run; NaN = no landing). The battery checks keep
  /// it above the reserve fraction plus homing_margin_s of hover, unless the way home took longer than estimated.
  double min_landing_battery_fraction = std::numeric_limits<double>::quiet_NaN();
  /// Flights home that a battery check or a deferral started (this run), and the largest amount by which one took
  /// longer than the time home estimated when it started (s; < 0: every estimate was long; NaN: none). What the
  /// homing margin is there for: above it the robot would have landed under its reserve.
  std::uint32_t homing_flights_measured = 0;
  double homing_max_overrun_s = std::numeric_limits<double>::quiet_NaN();
  GviFlightTally gvi;  ///< this run's GVI flights: cut, resumed, deferred, and against their prediction
  std::vector<std::string> compartment_ids;
  std::vector<mission::CompartmentState> compartment_states;
  std::vector<Passage> passages;
  std::vector<double> compartment_seconds;  ///< simulated time spent in each compartment's explore + inspect
};

class MissionRunner {
 public:
  /// Fills the planners' robot, sensors, δ and height cap from the harness and its scenario.
  static Result<std::unique_ptr<MissionRunner>> create(sitl::Harness& harness, const MissionConfig& config,
                                                       MissionObserver* observer);
  ~MissionRunner();
  MissionRunner(const MissionRunner&) = delete;
  MissionRunner& operator=(const MissionRunner&) = delete;

  /// Flies the whole mission. Returns when it is done, failed or hit its time limit.
  MissionOutcome run();

  /// Called after every compartment is inspected and after every landing: the program writes a checkpoint.
  void set_checkpoint_hook(std::function<void()> hook) { checkpoint_hook_ = std::move(hook); }
  /// Resumes from an earlier run (call before run()): compartment states, manholes and their passages, sorties
  /// and time flown. The map and the ground truth are restored by the caller. run() then starts a new sortie
  /// from home. False when the checkpoint does not fit this scenario.
  bool restore(std::span<const mission::CompartmentState> states, std::uint32_t manholes_traversed,
               std::uint32_t traversal_aborts, std::uint32_t step_clears, std::uint32_t path_guard_stops,
               std::vector<Passage> passages, std::vector<double> compartment_seconds, std::uint32_t sorties,
               TimeNs mission_time_ns);
  [[nodiscard]] std::uint32_t sortie() const { return sortie_; }
  [[nodiscard]] std::uint32_t traversal_aborts() const { return traversal_aborts_; }
  [[nodiscard]] std::uint32_t step_clears() const { return step_clears_; }
  [[nodiscard]] std::uint32_t path_guard_stops() const { return path_guard_stops_; }
  [[nodiscard]] const std::vector<Passage>& passages() const { return passages_; }
  [[nodiscard]] const std::vector<double>& compartment_seconds() const { return compartment_seconds_; }
  /// Per compartment: GVI flights flown, and the rest of a GVI flight the battery cut (empty: none) — kept in the
  /// checkpoint, so that a resumed mission resumes the cut flight (MissionConfig::gvi_resume_cut_flights).
  [[nodiscard]] const std::vector<std::uint32_t>& gvi_flights() const { return gvi_flights_; }
  [[nodiscard]] const std::vector<mission::Path>& gvi_remainders() const { return gvi_remainders_; }
  /// min_predicted_s_per_m2_ (NaN: none yet), which gvi_defer_before_leaving scales to a compartment not yet
  /// planned; kept in the checkpoint.
  [[nodiscard]] double gvi_predicted_s_per_m2() const { return min_predicted_s_per_m2_; }
  /// Restores them (call before run()). False when they do not fit this scenario's compartments, or when
  /// `predicted_s_per_m2` is neither NaN nor a positive finite number.
  bool restore_gvi_progress(std::vector<std::uint32_t> flights, std::vector<mission::Path> remainders,
                            double predicted_s_per_m2 = std::numeric_limits<double>::quiet_NaN());
  /// [from, to]: the walls looked at from all their viewing points without a manhole confirmed (this run and any
  /// it resumed), in index order — kept in the checkpoint so that a resumed mission does not look again.
  [[nodiscard]] std::vector<std::array<std::size_t, 2>> walls_without_manhole() const;
  /// With restore(): the walls an earlier run found without a manhole. False (nothing changed) when an index
  /// is out of range.
  bool restore_walls_without_manhole(std::span<const std::array<std::size_t, 2>> walls);
  /// Simulated flight time so far, over all sorties (and runs, when resumed).
  [[nodiscard]] TimeNs mission_time_ns() const;
  /// Σ over compartments of unvisited 0, explored 1, inspected or unreachable 2 (a sortie's progress).
  [[nodiscard]] std::size_t progress_score() const;

  [[nodiscard]] const mission::MissionModes& modes() const { return modes_; }
  [[nodiscard]] const mission::GlobalGraph& global_graph() const { return *global_; }
  [[nodiscard]] const std::vector<map::Aabb>& priors() const { return priors_; }

 private:
  MissionRunner(sitl::Harness& harness, const MissionConfig& config, MissionObserver* observer);

  // One function per mode: each flies, then returns the event for the mode machine.
  mission::Event explore();
  mission::Event inspect();
  struct GviFlight {
    bool flown = false;         ///< completed (fly_route's verdict)
    bool guard_stop = false;    ///< the path guard stopped it on the way (part of the path unflown)
    bool skipped = false;       ///< a resumed rest: a stretch of it not reached or not finished (left to a pass)
    bool cut = false;           ///< the battery stopped it (no contact, no guard stop)
    std::size_t rest_from = 0;  ///< with cut: the path's waypoint the rest starts at (the leg it was on)
    [[nodiscard]] bool whole() const { return flown && !guard_stop && !skipped; }
  };
  /// Flies one GVI path of compartment c with the GVI guidance (corner arcs), logs it (gvi_flown) and, when the
  /// battery cut it, keeps the rest for the next sortie (gvi_resume_cut_flights). model_s: the plan's modelled
  /// flight and reference_s guidance's own time for the path (GviStats::reference_flight_s; NaN: none, a resumed
  /// rest).
  GviFlight fly_gvi(std::size_t c, std::uint32_t pass, const mission::Path& path, double model_s, double reference_s);
  /// The rest of compartment c's cut GVI flight, flown first when the next sortie inspects it, in the stretches
  /// still free for the planner's box (a segment that is not is flown round on the global graph): true when some
  /// of it was flown (`flight`: whole, cut again, or with stretches not reached); false when none could be (none
  /// free, no way to any, or the battery or a contact before the first), and the compartment is planned as a
  /// residual instead.
  bool resume_gvi(std::size_t c, mission::Path rest, GviFlight& flight);
  mission::Event transit();
  /// The known passage joining compartments a and b (either direction), or passages_.end().
  std::vector<Passage>::iterator passage_between(std::size_t a, std::size_t b);
  mission::Event approach_manhole();
  mission::Event traverse_manhole();
  mission::Event return_home();
  mission::Event land();

  mission::NextCompartmentQuery next_query();
  [[nodiscard]] bool wide_route(std::span<const mission::Waypoint> route) const;
  /// A large opening in the wall between adjacent compartments `from` and `to`: every free window (the robot
  /// box plus `clearance_m` on every side, 0.15 m either side of the wall plane found in the map),
  /// nearest to `near` first, each as the points 0.8 m in front of it, its centre and 0.8 m behind it. False
  /// when there is none (a plain wall, or a manhole the robot passes only slowly and centred).
  bool open_windows(std::size_t from, std::size_t to, const Eigen::Vector3d& near, double clearance_m,
                    std::vector<std::array<Eigen::Vector3d, 3>>& windows) const;
  /// Global route from the robot to the front of one of open_windows() (the nearest of the first 8 that links),
  /// then through it; false when there is none.
  bool route_through_window(std::size_t from, std::size_t to, mission::Path& route);
  void announce_window(std::size_t from, std::size_t to);  ///< the "open_window" event of the last route
  /// Records the large opening `from` → `to` just flown as an open passage, the robot now in `to`: kArrived.
  mission::Event arrived_through_open_space(std::size_t from, std::size_t to);
  /// Flies compartment by compartment through known passages to `compartment`; false if there is no route
  /// or a flight fails.
  bool fly_to_compartment(std::size_t compartment);
  /// Flies a known passage: a large opening through the map, a manhole along its known axis (twice at most, the
  /// second slower, backing out in between), and when that leaves the clearance budget both times — or at once
  /// when the manhole leaves less than known_manhole_min_budget_m — the manhole as the first time, re-detected
  /// from this side (traverse_detected).
  bool fly_passage(const Passage& passage, bool reverse);
  /// The first-time traversal of the manhole `opening` (normal from `from` into `to`): approach point, the
  /// opening re-confirmed from there, alignment on the refined axis, the slow centred path through with the
  /// clearance budget on every tick; on an abort the robot backs out. Fills `through` and `opening_out` (the
  /// refined opening) and returns kTraversed with the robot in `to`, else kTraversalAborted.
  /// h_.fly with guidance's cross-track gain (MissionConfig::traverse_cross_track_gain_per_s) for this flight only.
  sitl::FlightResult fly_through(std::span<const mission::Waypoint> path, TimeNs timeout_ns,
                                 const sitl::FlightMonitor& monitor = {});
  mission::Event traverse_detected(const mission::OpeningCandidate& opening, std::size_t from, std::size_t to,
                                   std::vector<mission::TraversalWaypoint>& through,
                                   mission::OpeningCandidate& opening_out, double& max_tracking_error_m);
  /// Fits the traversal's approach and exit distances to the map around `opening`'s axis
  /// (mission::fit_axis_distances): stops where the turning box, legs where the bare box (the through heading is
  /// held) meets no occupied voxel (unknown counts as free: beyond the wall is what the LiDAR sees through the
  /// opening), the legs from where the robot box clears the wall plate's voxels. Sets them on the traversal and
  /// emits `traversal_axis_fitted` when a side is shortened or blocked.
  void fit_traversal_axis(const mission::OpeningCandidate& opening, std::size_t from, std::size_t to);
  /// On the robot's first arrival in compartment `c` (this run): every neighbour of it that was given up
  /// (unreachable), and whose wall from `c` has not been looked at, goes back to unvisited
  /// (MissionModes::reopen; event compartment_reopened): a compartment given up from one side may have its
  /// manhole in another wall, seen only once the robot is on that side.
  void reopen_neighbours(std::size_t c);
  /// Compartments from `from` to `to` through known passages (empty when none; {from} when equal).
  std::vector<std::size_t> passage_route(std::size_t from, std::size_t to) const;
  double passage_route_cost_m(std::size_t from, std::size_t to) const;
  /// How fly_route heads the body: as the path's waypoints say (VE and GVI paths, checked with the turning box), or
  /// at a held axis-aligned heading (the global graph's routes, checked with the axis-aligned box; see
  /// MissionConfig::route_axis_heading).
  enum class Heading : std::uint8_t { kAsPlanned, kAxisHeld };
  bool fly_route(const mission::Path& route, double timeout_s, const char* what, Heading heading);
  /// The axis-aligned heading nearest the body's, turned to at rest when the body is further than
  /// route_turn_at_rest_rad off it and the turning box is clear here (else the route's first leg turns it);
  /// nullopt when the turn made contact.
  std::optional<double> turn_to_axis_heading();
  bool fly_to_point(const Eigen::Vector3d& target, double timeout_s, const char* what);
  /// After a flight: when the map puts the robot's turning box in collision (tracking error, or structure mapped
  /// beside it in flight), every planner refuses to start there; fly slowly, yaw held, to the nearest point
  /// within step_clear_max_m where the turning box (else the bare box) is free. False when there is none.
  bool step_clear(const char* after);
  struct Homing {
    double remaining_fraction = 0.0;
    double usable_s = 0.0;  ///< battery above the reserve, in hover seconds
    double route_m = 0.0;   ///< the way home in metres at speed_mps (measured hops as their time × speed)
    double speed_mps = 1.0;
    double margin_s = 0.0;
  };
  [[nodiscard]] Homing homing_estimate();  // not const: passage_between hands out a mutable iterator
  bool battery_low();
  /// The plan's predicted flight × gvi_defer_factor, and the homing check with it taken off the usable endurance:
  /// set when the way home would then not fit (none: it fits, the rule is off, or the plan has no prediction).
  struct NoFit {
    double flight_s = 0.0;
    Homing estimate;
    mission::HomingDecision decision;
  };
  [[nodiscard]] std::optional<NoFit> gvi_flight_does_not_fit(const mission::GviPlan& plan);
  /// Before a compartment's first GVI flight: true (and the battery preempts) when this sortie has inspected a
  /// compartment already and the flight, as predicted, would not leave the way home (gvi_flight_does_not_fit).
  bool defer_inspection(std::size_t compartment, const mission::GviPlan& plan);
  /// Before leaving for `target` (transit, manhole approach): true (and the battery preempts) when
  /// gvi_defer_before_leaving's prediction says its inspection would not leave the way home. `through_manhole`:
  /// the way there is a new manhole (else the known passages' route, whose manholes count the same way).
  bool defer_before_leaving(std::size_t target, bool through_manhole);
  /// Before a later GVI pass (`pass` ≥ 1) after a flight that completed its plan: true (event gvi_residual_skipped)
  /// when its flight, predicted as for defer_inspection, would not leave the way home; the compartment then counts
  /// as inspected by its earlier passes.
  bool skip_residual(std::size_t compartment, std::uint32_t pass, const mission::GviPlan& plan);
  /// Keeps the sortie's first estimate of the time home made when the battery turned the robot home.
  void note_homing_estimate(double time_home_s);
  /// Horizontal distance from the start (m): the report's home_error_m.
  [[nodiscard]] double distance_from_home_m() const;
  void emit(const std::string& kind, const std::string& detail, const std::string& json = {});
  void progress();
  void record_transition(const mission::Transition& t);
  [[nodiscard]] std::optional<std::size_t> compartment_containing(const Eigen::Vector3d& p) const;
  [[nodiscard]] bool adjacent(std::size_t a, std::size_t b) const;

  sitl::Harness& h_;
  MissionConfig config_;
  MissionObserver* observer_ = nullptr;
  mission::MissionModes modes_;
  std::unique_ptr<mission::GlobalGraph> global_;
  std::unique_ptr<mission::VolumetricExplorer> explorer_;
  std::unique_ptr<map::LidarRays> gain_rays_;
  std::unique_ptr<map::CameraRays> gvi_rays_;
  std::unique_ptr<mission::ManholeDetector> detector_;
  std::unique_ptr<mission::ManholeTracker> tracker_;
  std::unique_ptr<mission::ManholeTraversal> traversal_;

  std::vector<map::Aabb> priors_;
  std::vector<std::string> ids_;
  std::vector<std::pair<std::size_t, std::size_t>> connections_;
  std::vector<Passage> passages_;
  /// [from · n + to]: the wall from compartment `from` into `to` was looked at from all its viewing points and
  /// no manhole was confirmed; the next approach to `to` looks from another visited neighbour (this run only).
  std::vector<std::uint8_t> wall_without_manhole_;
  std::uint8_t& wall_mark(std::size_t from, std::size_t to) {
    return wall_without_manhole_[from * priors_.size() + to];
  }
  [[nodiscard]] std::uint8_t wall_mark(std::size_t from, std::size_t to) const {
    return wall_without_manhole_[from * priors_.size() + to];
  }
  /// [c]: how often the robot has reached compartment c to explore it and reopened its neighbours given up before
  /// (at most kMaxNeighbourReopens per run). Once was not enough: a sortie cut by the battery in c sends c back to
  /// unvisited, and the next sortie may try the reopened neighbour first, find no visited compartment with a wall
  /// into it, and give it up again (random layout seed 60: K4, behind a large opening from K5 only).
  std::vector<std::uint8_t> neighbours_reopened_;
  static constexpr std::uint8_t kMaxNeighbourReopens = 3;
  std::size_t reopened_ = 0;  ///< compartments reopened (progress_score counts them as the give-up they undid)
  std::vector<double> compartment_seconds_;
  /// [c]: VE has judged compartment c once, a path or explored (its first look done:
  /// MissionConfig::ve_first_look_min_gain_m3). A resumed run takes every compartment with time spent in it as
  /// looked into.
  std::vector<std::uint8_t> looked_inside_;
  /// GVI flights flown in each compartment (whole or cut): a compartment a battery cut sent back plans its residual.
  std::vector<std::uint32_t> gvi_flights_;
  /// The rest of the GVI path a battery cut stopped, per compartment (empty: none; gvi_resume_cut_flights).
  std::vector<mission::Path> gvi_remainders_;
  /// The fewest predicted seconds per m² of its compartment's prior of a whole plan flown whole (not a residual, not
  /// a plan most of whose viewpoints were unreachable; NaN: none yet).
  double min_predicted_s_per_m2_ = std::numeric_limits<double>::quiet_NaN();
  /// Of the last fly_route: the index in its path of the waypoint guidance was flying to when it ended.
  std::size_t last_route_target_ = 0;
  /// The last through flight's largest |offset| from the manhole's axis, across and up (m), for its event.
  std::array<double, 2> through_offset_m_{};
  std::vector<double> graph_m_, straight_m_;  // next_query()'s answers
  std::size_t physical_ = 0;                  ///< the compartment the robot is in
  double max_height_m_ = 0.0;
  double floor_z_m_ = 0.0;
  Eigen::Vector3d home_ = Eigen::Vector3d::Zero();
  std::uint64_t ve_iteration_ = 0;
  std::uint32_t sortie_ = 1;
  std::uint32_t inspected_this_sortie_ = 0;
  std::uint32_t traversal_aborts_ = 0;
  std::uint32_t step_clears_ = 0;
  std::uint32_t path_guard_stops_ = 0;
  /// The route fly_route is flying while the path guard watches it (null: none), and the guard's verdict once it
  /// stopped the flight.
  const mission::Path* guarded_route_ = nullptr;
  mission::Path held_route_;  ///< fly_route's copy of a route at its held heading (Heading::kAxisHeld)
  bool guard_tripped_ = false;
  mission::PathGuardVerdict guard_verdict_;
  TimeNs flight_ns_ = 0;  ///< simulated time of previous sorties
  TimeNs sortie_start_ns_ = 0;
  bool time_limit_hit_ = false;
  bool battery_preempted_ = false;
  /// The time home estimated when the battery check or a deferral turned the robot home, and when (NaN: not
  /// turned home by the battery this sortie); land() compares it with the flight.
  double homing_estimate_s_ = std::numeric_limits<double>::quiet_NaN();
  TimeNs homing_estimate_ns_ = 0;
  double min_landing_fraction_ = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t homing_flights_measured_ = 0;
  GviFlightTally gvi_tally_;
  double homing_max_overrun_s_ = std::numeric_limits<double>::quiet_NaN();
  std::optional<mission::OpeningCandidate> chosen_opening_;
  Eigen::Vector3d last_window_ = Eigen::Vector3d::Zero();  ///< centre of route_through_window's window
  double last_window_clearance_m_ = 0.0;                   ///< ... and the clearance it was found with
  std::string window_failure_;                             ///< why route_through_window found no route (for the event)
  std::function<void()> checkpoint_hook_;
  bool restored_ = false;
  std::string end_reason_;
  // Scan listener state: the detector runs on scans only while `detecting_`.
  bool detecting_ = false;
  mission::WallHint hint_;
  TimeNs last_progress_ns_ = 0;
  struct DetectStats {
    unsigned long long scans = 0, no_wall = 0, candidates = 0, rejected_small = 0, rejected_not_closed = 0,
                       rejected_size = 0, rejected_blocked = 0;
  } detect_stats_;
};

}  // namespace ballast::autonomy
