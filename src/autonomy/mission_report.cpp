#include "autonomy/mission_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>

#include "sim/render.hpp"

namespace ballast::autonomy {

namespace {

std::string fmt(const char* format, auto... args) {
  char buffer[1024];
  std::snprintf(buffer, sizeof buffer, format, args...);
  return buffer;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out.push_back('\\');
    out.push_back(c);
  }
  return out + "\"";
}

/// The paper's Table I (DESIGN §1) and its simulated sim18 run (§V-A).
struct PaperRow {
  const char* scenario;
  const char* trial;
  int compartments;
  double v_e_m3;
  double s_c_m2;
  double lambda_percent;
  double rho;
  double delta_max_m;
  double mission_time_s;  ///< 0 = not given
};
constexpr PaperRow kPaper[] = {
    {"exp1", "Exp 1", 3, 343.2, 288.89, 87.95, 102972, 1.25, 0},
    {"exp2", "Exp 2", 6, 429.5, 477.19, 95.99, 115883, 1.5, 0},
    {"exp3", "Exp 3", 3, 207.5, 299.47, 92.48, 152158, 1.25, 0},
    {"sim18", "simulated 18-compartment tank (§V-A)", 18, 0, 0, 0, 0, 1.25, 1200},
};

const PaperRow* paper_row(const std::string& scenario) {
  for (const PaperRow& r : kPaper) {
    if (scenario == r.scenario) return &r;
  }
  return nullptr;
}

std::array<std::uint8_t, 3> mode_colour(mission::Mode mode) {
  switch (mode) {
    case mission::Mode::kExplore:
      return {30, 110, 230};
    case mission::Mode::kInspect:
      return {0, 0, 0};
    case mission::Mode::kTransit:
      return {150, 70, 200};
    case mission::Mode::kManholeApproach:
      return {240, 140, 0};
    case mission::Mode::kManholeTraverse:
      return {220, 0, 0};
    case mission::Mode::kReturnHome:
      return {90, 90, 90};
    default:
      return {0, 0, 0};
  }
}

}  // namespace

std::vector<CompartmentReport> compartment_coverage(const sim::Simulator& sim) {
  const auto& compartments = sim.scenario().compartments;
  std::vector<CompartmentReport> out(compartments.size());
  std::vector<double> seen(compartments.size(), 0.0);
  const auto& samples = sim.samples().samples();
  const auto& inspectable = sim.inspectable().inspectable;
  const auto& seen_m = sim.seen_distance_m();
  const double delta = sim.scenario().mission.delta_max_m;
  for (std::size_t i = 0; i < samples.size() && i < inspectable.size(); ++i) {
    const sim::SurfaceSample& s = samples[i];
    if (!s.in_vc || inspectable[i] == 0) continue;
    const Eigen::Vector3d free_side = (s.position_m + 0.002f * s.normal).cast<double>();
    for (std::size_t c = 0; c < compartments.size(); ++c) {
      if (!compartments[c].interior.contains(free_side)) continue;
      out[c].inspectable_m2 += static_cast<double>(s.area_m2);
      if (i < seen_m.size() && static_cast<double>(seen_m[i]) <= delta) seen[c] += static_cast<double>(s.area_m2);
      break;
    }
  }
  for (std::size_t c = 0; c < compartments.size(); ++c) {
    out[c].id = compartments[c].id;
    out[c].true_coverage = out[c].inspectable_m2 > 0 ? seen[c] / out[c].inspectable_m2 : 0.0;
  }
  return out;
}

Status write_report_json(const std::filesystem::path& file, const MissionReport& r) {
  std::ofstream out(file);
  if (!out) return Error{file.string() + ": cannot open for writing"};
  const map::SurfaceMetrics& m = r.surface;
  out << "{\n";
  out << "  \"scenario\": " << quoted(r.scenario) << ",\n";
  out << "  \"seed\": " << r.seed << ",\n";
  out << "  \"completed\": " << (r.completed ? "true" : "false") << ",\n";
  out << "  \"reason\": " << quoted(r.reason) << ",\n";
  out << fmt(
      "  \"compartments_total\": %zu,\n  \"compartments_inspected\": %zu,\n  \"compartments_unreachable\": %zu,\n"
      "  \"compartments_inspection_failed\": %zu,\n",
      r.compartments_total, r.compartments_inspected, r.compartments_unreachable, r.compartments_inspection_failed);
  out << fmt(
      "  \"manholes_traversed\": %u,\n  \"traversal_aborts\": %u,\n  \"step_clears\": %u,\n"
      "  \"path_guard_stops\": %u,\n",
      r.manholes_traversed, r.traversal_aborts, r.step_clears, r.path_guard_stops);
  out << "  \"returned_home\": " << (r.returned_home ? "true" : "false") << ",\n";
  out << fmt("  \"home_error_m\": %.3f,\n  \"sorties\": %u,\n", r.home_error_m, r.sorties);
  const auto number_or_null = [](double v, const char* format) { return std::isfinite(v) ? fmt(format, v) : "null"; };
  out << "  \"landing_battery_min\": " << number_or_null(r.min_landing_battery_fraction, "%.4f") << ",\n";
  out << fmt("  \"homing_flights_measured\": %u,\n", r.homing_flights_measured);
  out << "  \"homing_max_overrun_s\": " << number_or_null(r.homing_max_overrun_s, "%.1f") << ",\n";
  out << fmt(
      "  \"gvi_flights\": {\"flown\": %u, \"whole\": %u, \"cut\": %u, \"resumed\": %u, \"deferred\": %u, "
      "\"residuals_skipped\": %u, \"predicted\": %u, \"max_over_prediction_s\": ",
      r.gvi.flown, r.gvi.whole, r.gvi.cut, r.gvi.resumed, r.gvi.deferred, r.gvi.residuals_skipped, r.gvi.predicted);
  out << number_or_null(r.gvi.max_over_prediction_s, "%.2f") << "},\n";
  out << fmt("  \"collisions\": %zu,\n  \"min_clearance_m\": %.3f,\n", r.collisions, r.min_clearance_m);
  {
    const sim::ClosestApproach& c = r.closest;
    out << fmt(
        "  \"closest_approach\": {\"t_s\": %.2f, \"mode\": \"%s\", \"piece\": \"%s\", \"body_m\": [%.3f, %.3f, %.3f], "
        "\"point_m\": [%.3f, %.3f, %.3f], \"speed_mps\": %.3f},\n",
        ns_to_seconds(c.stamp_ns), r.closest_mode.c_str(), c.known ? sim::label_name(c.label) : "none",
        c.robot_position_m.x(), c.robot_position_m.y(), c.robot_position_m.z(), c.point_m.x(), c.point_m.y(),
        c.point_m.z(), c.speed_mps);
    const auto object = [&out](const char* key, const std::vector<std::pair<std::string, double>>& values,
                               const char* number) {
      out << "  \"" << key << "\": {";
      for (std::size_t k = 0; k < values.size(); ++k) {
        out << (k == 0 ? "" : ", ") << '"' << values[k].first << "\": " << fmt(number, values[k].second);
      }
      out << "},\n";
    };
    object("time_by_mode_s", r.seconds_by_mode, "%.2f");
    object("min_clearance_by_mode", r.clearance_by_mode, "%.3f");
  }
  out << fmt("  \"mission_time_s\": %.2f,\n  \"path_length_m\": %.2f,\n", r.mission_time_s, r.path_length_m);
  out << fmt("  \"V_E_tot_m3\": %.2f,\n  \"S_mapped_m2\": %.2f,\n  \"S_C_tot_m2\": %.2f,\n  \"lambda_C\": %.5f,\n",
             m.known_volume_m3, m.mapped_surface_m2, m.inspected_surface_m2, m.coverage_ratio);
  out << fmt("  \"lambda_C_own_voxels\": %.5f,\n", m.coverage_ratio_own);
  out << fmt("  \"lambda_C_all_mapped\": %.5f,\n  \"S_mapped_all_m2\": %.2f,\n  \"vc_reach_top_m\": %s,\n",
             r.surface_all.coverage_ratio, r.surface_all.mapped_surface_m2,
             std::isfinite(r.reach_top_m) ? fmt("%.3f", r.reach_top_m).c_str() : "null");
  out << fmt("  \"true_coverage\": %.5f,\n  \"inspectable_m2\": %.2f,\n  \"seen_inspectable_m2\": %.2f,\n",
             r.true_coverage, r.inspectable_m2, r.seen_inspectable_m2);
  out << fmt("  \"rho_points_per_m2\": %.1f,\n  \"delta_max_m\": %.3f,\n  \"map_resolution_m\": %.3f,\n",
             m.points_per_m2, r.delta_max_m, r.map_resolution_m);
  out << fmt("  \"gvi_passes\": %u,\n  \"map_hold_after_returns\": %u,\n", r.gvi_passes, r.map_hold_after_returns);
  out << fmt("  \"wall_time_s\": %.2f,\n  \"speed_up\": %.2f,\n", r.wall_time_s, r.speed_up);
  out << "  \"trajectory_digest\": " << quoted(r.trajectory_digest) << ",\n";
  out << fmt(
      "  \"scans_integrated\": %llu,\n  \"scans_dropped\": %llu,\n  \"camera_frames\": %llu,\n  \"events\": %llu,\n",
      static_cast<unsigned long long>(r.scans_integrated), static_cast<unsigned long long>(r.scans_dropped),
      static_cast<unsigned long long>(r.camera_frames), static_cast<unsigned long long>(r.events));
  out << "  \"compartments\": [";
  for (std::size_t i = 0; i < r.compartments.size(); ++i) {
    const CompartmentReport& c = r.compartments[i];
    out << (i ? ",\n" : "\n")
        << fmt("    {\"id\": %s, \"state\": %s, \"true_coverage\": %.5f, \"inspectable_m2\": %.2f, \"seconds\": %.1f}",
               quoted(c.id).c_str(), quoted(c.state).c_str(), c.true_coverage, c.inspectable_m2, c.seconds);
  }
  out << "\n  ],\n  \"manholes\": [";
  for (std::size_t i = 0, n = 0; i < r.passages.size(); ++i) {
    const Passage& p = r.passages[i];
    if (p.open) continue;
    out << (n++ ? ",\n" : "\n")
        << fmt("    {\"from\": %s, \"to\": %s, \"centre\": [%.3f, %.3f, %.3f], \"width_m\": %.3f, \"height_m\": %.3f}",
               quoted(r.compartment_ids[p.from]).c_str(), quoted(r.compartment_ids[p.to]).c_str(),
               p.opening.centre_enu.x(), p.opening.centre_enu.y(), p.opening.centre_enu.z(), p.opening.width_m,
               p.opening.height_m);
  }
  out << "\n  ],\n  \"tasks\": [";
  for (std::size_t i = 0; i < r.tasks.size(); ++i) {
    const auto& t = r.tasks[i];
    out << (i ? ",\n" : "\n")
        << fmt("    {\"name\": %s, \"runs\": %llu, \"mean_us\": %.1f, \"max_us\": %.1f, \"overruns\": %llu}",
               quoted(t.name).c_str(), static_cast<unsigned long long>(t.runs), t.mean_us, t.max_us,
               static_cast<unsigned long long>(t.overruns));
  }
  out << "\n  ]\n}\n";
  if (!out) return Error{file.string() + ": write failed"};
  return {};
}

Status write_report_md(const std::filesystem::path& file, const MissionReport& r) {
  std::ofstream out(file);
  if (!out) return Error{file.string() + ": cannot open for writing"};
  const map::SurfaceMetrics& m = r.surface;
  out << "# Mission report: " << r.scenario << " (seed " << r.seed << ")\n\n";
  out << "**" << (r.completed ? "Completed" : "Not completed") << "** — " << r.reason << ". ";
  out << fmt("%zu/%zu compartments inspected, %u manholes traversed, %s, %zu collisions, %u sortie(s).\n\n",
             r.compartments_inspected, r.compartments_total, r.manholes_traversed,
             r.returned_home ? "returned home" : "NOT home", r.collisions, r.sorties);
  out << "![top-down view](plan.png)\n\n";
  out << "## Table I (the paper's layout)\n\n";
  out << "| | compartments | V_E,tot m³ | S_C,tot m² | λ_C % | ϱ pts/m² | δ_max m | mission time s | true coverage % "
         "|\n";
  out << "|---|---|---|---|---|---|---|---|---|\n";
  out << fmt("| **Ballast** | %zu | %.1f | %.2f | %.2f | %.0f | %.2f | %.0f | %.2f |\n", r.compartments_inspected,
             m.known_volume_m3, m.inspected_surface_m2, 100.0 * m.coverage_ratio, m.points_per_m2, r.delta_max_m,
             r.mission_time_s, 100.0 * r.true_coverage);
  if (const PaperRow* p = paper_row(r.scenario)) {
    auto num = [](double v, const char* f) { return v > 0 ? fmt(f, v) : std::string("—"); };
    out << "| paper, " << p->trial << " | " << p->compartments << " | " << num(p->v_e_m3, "%.1f") << " | "
        << num(p->s_c_m2, "%.2f") << " | " << num(p->lambda_percent, "%.2f") << " | " << num(p->rho, "%.0f") << " | "
        << fmt("%.2f", p->delta_max_m) << " | " << num(p->mission_time_s, "%.0f") << " | — |\n";
  } else {
    out << "| paper | — (not one of the paper's scenarios) | | | | | | | |\n";
  }
  out << "\nλ_C is the share of the mapped V_C surface (voxel faces on free space) the camera saw within δ_max, "
         "from the robot's own map, as in the paper: a face counts when the camera saw its voxel, or saw the free "
         "voxel in front of it looking towards it (that voxel held the surface then, and the LiDAR cleared it later)";
  out << fmt("; over the faces of voxels seen themselves only it is %.2f %%.", 100.0 * m.coverage_ratio_own);
  out << " *True coverage* is the simulator's ground truth: the share of the V_C surface that is inspectable at all "
         "(seen-able from some collision-free pose under the height cap) that the camera saw within δ_max.";
  if (std::isfinite(r.reach_top_m)) {
    out << fmt(
        " Under the height cap V_C stops at z = %.2f m, the highest surface the camera can see within δ_max "
        "from under the cap; over all the mapped surface, above that too, λ_C is %.2f %% (%.1f of %.1f m²).",
        r.reach_top_m, 100.0 * r.surface_all.coverage_ratio, r.surface_all.inspected_surface_m2,
        r.surface_all.mapped_surface_m2);
  }
  out << "\n\n";
  out << "## Mission\n\n| field | value |\n|---|---|\n";
  out << fmt("| mission time | %.1f s (simulated) |\n| path length | %.1f m |\n", r.mission_time_s, r.path_length_m);
  if (r.closest.known) {
    out << fmt("| min clearance | %.3f m: %s at (%.2f, %.2f, %.2f), t = %.1f s, %s, %.2f m/s |\n", r.min_clearance_m,
               sim::label_name(r.closest.label), r.closest.point_m.x(), r.closest.point_m.y(), r.closest.point_m.z(),
               ns_to_seconds(r.closest.stamp_ns), r.closest_mode.c_str(), r.closest.speed_mps);
  } else {
    out << fmt("| min clearance | %.3f m |\n", r.min_clearance_m);
  }
  out << fmt(
      "| safety | %u path guard stop(s) (LiDAR returns in the body's way on a path the map said was free), "
      "%u step clear(s), %u traversal abort(s) |\n",
      r.path_guard_stops, r.step_clears, r.traversal_aborts);
  if (!r.seconds_by_mode.empty()) {
    double total = 0.0;
    for (const auto& [mode, seconds] : r.seconds_by_mode) total += seconds;
    out << "| time by mode |";
    for (std::size_t k = 0; k < r.seconds_by_mode.size(); ++k) {
      out << fmt("%s %s %.0f s (%.0f %%)", k == 0 ? "" : ",", r.seconds_by_mode[k].first.c_str(),
                 r.seconds_by_mode[k].second, total > 0.0 ? 100.0 * r.seconds_by_mode[k].second / total : 0.0);
    }
    out << " |\n";
  }
  if (!r.clearance_by_mode.empty()) {
    out << "| min clearance by mode |";
    for (std::size_t k = 0; k < r.clearance_by_mode.size(); ++k) {
      out << fmt("%s %s %.3f m", k == 0 ? "" : ",", r.clearance_by_mode[k].first.c_str(),
                 r.clearance_by_mode[k].second);
    }
    out << " |\n";
  }
  out << fmt("| home error | %.2f m |\n| wall time | %.1f s (%.1f× faster than real time) |\n", r.home_error_m,
             r.wall_time_s, r.speed_up);
  if (std::isfinite(r.min_landing_battery_fraction)) {
    out << fmt("| battery at landing | %.1f %% of the pack at the lowest", 100.0 * r.min_landing_battery_fraction);
    if (r.homing_flights_measured > 0 && std::isfinite(r.homing_max_overrun_s)) {
      out << fmt("; %u flight(s) home started by the battery, ", r.homing_flights_measured);
      out << (r.homing_max_overrun_s >= 0.0
                  ? fmt("the longest %.1f s over its estimate", r.homing_max_overrun_s)
                  : fmt("every one shorter than its estimate, by %.1f s at the least", -r.homing_max_overrun_s));
    }
    out << " |\n";
  }
  if (r.gvi.flown > 0 || r.gvi.deferred > 0) {
    const GviFlightTally& g = r.gvi;
    out << fmt(
        "| GVI flights | %u flown (%u whole, %u cut by the battery, %u rests resumed), %u deferred to the next "
        "sortie, %u residual passes skipped",
        g.flown, g.whole, g.cut, g.resumed, g.deferred, g.residuals_skipped);
    if (g.predicted > 0 && std::isfinite(g.max_over_prediction_s)) {
      const double over_s = g.max_over_prediction_s;
      out << fmt("; of %u predicted, ", g.predicted);
      if (over_s >= 0.05) {
        out << fmt("the longest %.1f s over its prediction", over_s);
      } else if (over_s <= -0.05) {
        out << fmt("every one shorter than its prediction, by %.1f s at the least", -over_s);
      } else {
        out << "the longest within 0.05 s of its prediction";
      }
    }
    out << " |\n";
  }
  out << fmt("| map | %.3f m voxels, %.1f m² mapped V_C surface, %.1f m² inspectable (ground truth) |\n",
             r.map_resolution_m, m.mapped_surface_m2, r.inspectable_m2);
  out << fmt("| LiDAR scans | %llu integrated, %llu dropped |\n| camera frames | %llu |\n",
             static_cast<unsigned long long>(r.scans_integrated), static_cast<unsigned long long>(r.scans_dropped),
             static_cast<unsigned long long>(r.camera_frames));
  out << "| trajectory digest | `" << r.trajectory_digest << "` |\n\n";
  out << "## Compartments\n\n| compartment | state | true coverage % | inspectable m² | explore + inspect s |\n";
  out << "|---|---|---|---|---|\n";
  for (const CompartmentReport& c : r.compartments) {
    out << fmt("| %s | %s | %.2f | %.2f | %.1f |\n", c.id.c_str(), c.state.c_str(), 100.0 * c.true_coverage,
               c.inspectable_m2, c.seconds);
  }
  out << "\n## Manholes traversed\n\n| from | to | centre (m) | width × height (m) |\n|---|---|---|---|\n";
  for (const Passage& p : r.passages) {
    if (p.open) continue;
    out << fmt("| %s | %s | (%.2f, %.2f, %.2f) | %.2f × %.2f |\n", r.compartment_ids[p.from].c_str(),
               r.compartment_ids[p.to].c_str(), p.opening.centre_enu.x(), p.opening.centre_enu.y(),
               p.opening.centre_enu.z(), p.opening.width_m, p.opening.height_m);
  }
  out << "\n## Tasks (lockstep executive; wall-clock execution times on this machine)\n\n";
  out << "| task | runs | mean µs | max µs | overruns |\n|---|---|---|---|---|\n";
  for (const auto& t : r.tasks) {
    out << fmt("| %s | %llu | %.0f | %.0f | %llu |\n", t.name.c_str(), static_cast<unsigned long long>(t.runs),
               t.mean_us, t.max_us, static_cast<unsigned long long>(t.overruns));
  }
  out << "\nFiles: `report.json` (these numbers), `events.jsonl` (every event), `path.csv` (trajectory, 10 Hz), "
         "`cameras.csv` (camera poses), `map.bt` / `coverage.ot` (octovis), `coverage.ply` (surface coloured by "
         "viewing distance), `plan.png`.\n";
  if (!out) return Error{file.string() + ": write failed"};
  return {};
}

Status write_coverage_ply(const std::filesystem::path& file, const map::VoxelMap& map, double delta_max_m,
                          const map::SurfaceFilter& vc) {
  const map::GridGeometry& grid = map.grid();
  struct Point {
    float x, y, z;
    std::uint8_t r, g, b;
    float distance;
  };
  std::vector<Point> points;
  for (map::VoxelIndex v = 0; v < map.voxel_count(); ++v) {
    if (map.occupancy(v) != map::Occupancy::kOccupied) continue;
    const map::Index3 i = grid.unlinear(v);
    bool face_free = false;
    const map::Index3 neighbours[6] = {{i.x - 1, i.y, i.z}, {i.x + 1, i.y, i.z}, {i.x, i.y - 1, i.z},
                                       {i.x, i.y + 1, i.z}, {i.x, i.y, i.z - 1}, {i.x, i.y, i.z + 1}};
    for (const map::Index3& n : neighbours) {
      if (map.occupancy(n) == map::Occupancy::kFree) {  // outside the lattice reads kOutside
        face_free = true;
        break;
      }
    }
    if (!face_free) continue;
    const Eigen::Vector3d c = grid.center_of(v);
    if (!vc.accepts(c)) continue;
    const std::uint16_t mm = map::surface_view_distance_mm(map, i);  // as λ_C counts it
    const double d = mm == map::VoxelMap::kUnseenMm ? std::numeric_limits<double>::infinity() : 1e-3 * mm;
    Point p{static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()), 220, 30, 30, -1.0f};
    if (d <= delta_max_m) {
      const double t = std::clamp(d / delta_max_m, 0.0, 1.0);  // green (near) … yellow (at δ_max)
      p.r = static_cast<std::uint8_t>(40 + 200 * t);
      p.g = 200;
      p.b = 40;
      p.distance = static_cast<float>(d);
    }
    points.push_back(p);
  }
  std::ofstream out(file, std::ios::binary);
  if (!out) return Error{file.string() + ": cannot open for writing"};
  out << "ply\nformat binary_little_endian 1.0\ncomment Ballast coverage: V_C surface voxels; green near, yellow at "
         "delta_max, red not seen within delta_max (view_distance -1)\n"
      << "element vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nproperty float view_distance\nend_header\n";
  for (const Point& p : points) {
    out.write(reinterpret_cast<const char*>(&p.x), 12);
    out.write(reinterpret_cast<const char*>(&p.r), 3);
    out.write(reinterpret_cast<const char*>(&p.distance), 4);
  }
  if (!out) return Error{file.string() + ": write failed"};
  return {};
}

Status write_mission_png(const std::filesystem::path& file, const sim::Simulator& sim,
                         const std::vector<TrackPoint>& track, const MissionReport& report) {
  sim::PlanOverlay overlay;
  overlay.title = fmt("%s mission: %zu/%zu compartments, %u manholes, true coverage %.1f %%, %.0f s",
                      report.scenario.c_str(), report.compartments_inspected, report.compartments_total,
                      report.manholes_traversed, 100.0 * report.true_coverage, report.mission_time_s);
  overlay.subtitle =
      fmt("flown path from above, coloured by mode; compartments shaded by the camera's coverage of "
          "their inspectable surface within delta_max %.2f m; %s",
          report.delta_max_m, report.completed ? "completed, home" : report.reason.c_str());
  for (const CompartmentReport& c : report.compartments) {
    overlay.shades.push_back({c.id, c.true_coverage, fmt("%.1f %% seen", 100.0 * c.true_coverage)});
  }
  // One polyline per run of equal mode.
  for (std::size_t i = 0; i < track.size();) {
    sim::PlanOverlay::Polyline line;
    line.colour = mode_colour(track[i].mode);
    line.thickness_px = track[i].mode == mission::Mode::kInspect ? 2.0 : 3.0;
    const mission::Mode mode = track[i].mode;
    if (i > 0) line.points_m.push_back(track[i - 1].position.head<2>());
    while (i < track.size() && track[i].mode == mode) line.points_m.push_back(track[i++].position.head<2>());
    overlay.polylines.push_back(std::move(line));
  }
  int k = 0;
  for (const Passage& p : report.passages) {
    if (p.open) continue;
    overlay.markers.push_back({p.opening.centre_enu.head<2>(), fmt("%d", ++k), {220, 0, 0}});
  }
  overlay.legend_title = "mission";
  for (const mission::Mode m :
       {mission::Mode::kExplore, mission::Mode::kInspect, mission::Mode::kTransit, mission::Mode::kManholeApproach,
        mission::Mode::kManholeTraverse, mission::Mode::kReturnHome}) {
    overlay.legend.push_back({mode_colour(m), std::string("path: ") + mission::to_string(m)});
  }
  overlay.legend.push_back({{220, 0, 0}, "manhole found and flown (numbered in order)"});
  overlay.legend.push_back({{190, 245, 190}, "compartment: all its surface seen"});
  overlay.legend.push_back({{250, 200, 200}, "compartment: nothing seen"});
  sim::PlanOptions options;
  options.overlay = &overlay;
  return sim::write_plan_png(sim.scenario(), sim.geometry(), file, options);
}

}  // namespace ballast::autonomy
