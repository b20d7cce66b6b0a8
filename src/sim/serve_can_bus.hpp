#pragma once
// The emulator's end of a local CAN bus at a filesystem path: a listening unix SOCK_SEQPACKET socket
// (one datagram = one struct can_frame, as drivers' LocalCanTransport moves them). Nodes join with
// dronecan::LocalCanTransport::connect(path). It behaves as a bus segment does: a frame this end sends
// reaches every connected node; a frame a node sends reaches this end and every other node (never the
// sender: SocketCAN's default, CAN_RAW_RECV_OWN_MSGS off). Used where the kernel has no CAN (this CI's
// kernel fails socket(PF_CAN) with EAFNOSUPPORT); with CAN, serve uses a real vcan/can interface instead.
//
// Non-blocking; fixed client table; no allocation after listen().
#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>

#include "core/result.hpp"
#include "drivers/autopilot/can_transport.hpp"
#include "drivers/io/unique_fd.hpp"

namespace ballast::sim {

struct LocalCanBusStats {
  std::uint64_t clients_accepted = 0;
  std::uint64_t clients_refused = 0;  ///< the client table was full
  std::uint64_t clients_left = 0;
  std::uint64_t frames_relayed = 0;        ///< node → other nodes
  std::uint64_t client_back_pressure = 0;  ///< a node's queue was full: it missed a frame
};

class LocalCanBus final : public drivers::dronecan::CanTransport {
 public:
  static constexpr std::size_t kMaxClients = 8;

  /// Listens at `path`. A stale socket file there is replaced; any other file is left alone (error).
  static Result<std::unique_ptr<LocalCanBus>> listen(const std::filesystem::path& path);
  ~LocalCanBus() override;  ///< closes every connection and removes the socket file
  LocalCanBus(const LocalCanBus&) = delete;
  LocalCanBus& operator=(const LocalCanBus&) = delete;

  /// To every connected node. kSent when at least one node took it, or when none is connected (a bus
  /// with no listener: the frame is on the wire, nobody hears it); kBackPressure when every node's
  /// queue was full.
  drivers::dronecan::SendResult send(const can_frame& frame) override;
  /// Accepts waiting nodes, then returns the next frame any node sent (relaying it to the others).
  /// Waits up to `timeout_ns` when nothing is queued.
  drivers::dronecan::ReceiveResult receive(can_frame& frame, TimeNs& stamp_ns, TimeNs timeout_ns) override;
  [[nodiscard]] const drivers::dronecan::CanTransportStats& stats() const override { return stats_; }

  [[nodiscard]] const LocalCanBusStats& bus_stats() const { return bus_stats_; }
  [[nodiscard]] std::size_t clients() const;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  LocalCanBus(drivers::io::UniqueFd listener, std::filesystem::path path)
      : listener_(std::move(listener)), path_(std::move(path)) {}
  void accept_waiting();
  void drop(std::size_t client);
  bool read_one(can_frame& frame);

  drivers::io::UniqueFd listener_;
  std::filesystem::path path_;
  std::array<drivers::io::UniqueFd, kMaxClients> clients_{};
  std::size_t next_client_ = 0;  // round robin, so one chatty node cannot starve the others
  drivers::dronecan::CanTransportStats stats_;
  LocalCanBusStats bus_stats_;
};

}  // namespace ballast::sim
