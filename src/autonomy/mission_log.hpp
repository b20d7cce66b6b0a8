#pragma once
// What a simulated mission leaves behind (docs/mission.md "Outputs"), written as it flies so that a crash
// loses at most the last second:
//   events.jsonl   one JSON object per event, flushed per line
//   path.csv       the ground-truth trajectory at 10 Hz with the mode and compartment, flushed every second
//   cameras.csv    the camera pose of every flown second at 10 Hz (for photo geotagging and the resume log)
// and, at the end, the report (report.json, report.md), the maps (map.bt, coverage.ot), the coloured
// surface (coverage.ply) and the top-down picture (plan.png). The progress line goes to a stream (a
// terminal gets one updating line, anything else plain lines every `plain_interval_s` of simulated time).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "autonomy/mission_runner.hpp"
#include "core/result.hpp"

namespace ballast::autonomy {

/// FNV-1a 64 over the bytes of every pose fed to it: the trajectory digest.
class TrajectoryDigest {
 public:
  TrajectoryDigest() = default;
  /// Continues a digest (a resumed mission) from its value().
  explicit TrajectoryDigest(std::uint64_t state) : hash_(state) {}
  void add(TimeNs t_ns, const Pose& pose);
  [[nodiscard]] std::uint64_t value() const { return hash_; }
  [[nodiscard]] std::string hex() const;

 private:
  void bytes(const void* data, std::size_t n);
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

struct TrackPoint {
  TimeNs t_ns = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  mission::Mode mode = mission::Mode::kIdle;
  std::int32_t compartment = -1;
};

class MissionRecorder final : public MissionObserver {
 public:
  /// Opens DIR/events.jsonl, DIR/path.csv, DIR/cameras.csv (truncating, or appending when `append`). Appending
  /// (a resumed mission) reads the earlier runs' path.csv back into track() and puts this run's clock after the
  /// log's last time, rounded up to a whole second plus one: the log stays in time order, and the earlier runs'
  /// rows stay as they were (a row that cannot be read is skipped and counted, skipped_rows()).
  static Result<std::unique_ptr<MissionRecorder>> open(const std::filesystem::path& dir, const Pose& body_to_camera,
                                                       bool append, std::FILE* progress, bool progress_is_terminal);
  ~MissionRecorder() override;

  void on_event(const MissionEvent& event) override;
  void on_tick(TimeNs now_ns, const Pose& true_pose, mission::Mode mode, std::int32_t compartment) override;
  void on_progress(const MissionProgress& progress) override;
  /// Ends the progress line (a newline on a terminal).
  void finish_progress();
  void set_coverage_probe(std::function<double()> probe) { coverage_probe_ = std::move(probe); }
  /// A resumed mission continues the earlier run's digest.
  void continue_digest(std::uint64_t state) { digest_ = TrajectoryDigest(state); }

  [[nodiscard]] const TrajectoryDigest& digest() const { return digest_; }
  [[nodiscard]] const std::vector<TrackPoint>& track() const { return track_; }  ///< the 10 Hz samples
  [[nodiscard]] std::uint64_t events() const { return events_; }
  /// Added to the simulator's clock in everything logged: 0, or the end of the earlier runs' log when appending.
  [[nodiscard]] TimeNs clock_offset_ns() const { return clock_offset_ns_; }
  [[nodiscard]] std::uint64_t skipped_rows() const { return skipped_rows_; }

 private:
  MissionRecorder() = default;
  void read_earlier_log(const std::filesystem::path& dir);
  std::ofstream events_out_, path_out_, cameras_out_;
  Pose body_to_camera_;
  TrajectoryDigest digest_;
  std::vector<TrackPoint> track_;
  TimeNs next_sample_ns_ = 0;
  TimeNs next_flush_ns_ = 0;
  std::uint64_t events_ = 0;
  TimeNs clock_offset_ns_ = 0;
  std::uint64_t skipped_rows_ = 0;
  std::FILE* progress_ = nullptr;
  bool terminal_ = false;
  TimeNs next_plain_ns_ = 0;
  std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
  std::function<double()> coverage_probe_;
  bool line_open_ = false;
};

}  // namespace ballast::autonomy
