#include "sim/serve_can_bus.hpp"

#include <cerrno>
#include <cstring>

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include "drivers/io/clock.hpp"
#include "drivers/io/errno_text.hpp"

namespace ballast::sim {

namespace dc = drivers::dronecan;
using drivers::io::errno_text;
using drivers::io::UniqueFd;

Result<std::unique_ptr<LocalCanBus>> LocalCanBus::listen(const std::filesystem::path& path) {
  const std::string what = "local can bus " + path.string();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string text = path.string();
  if (text.empty() || text.size() >= sizeof(addr.sun_path)) {
    return Error{what + ": the path must be 1 to " + std::to_string(sizeof(addr.sun_path) - 1) + " bytes"};
  }
  std::memcpy(addr.sun_path, text.c_str(), text.size());
  struct stat st {};
  if (::lstat(text.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) return Error{what + ": a file that is not a socket is in the way (not removed)"};
    ::unlink(text.c_str());  // a socket left by an earlier run
  }
  UniqueFd fd(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return Error{what + ": socket: " + errno_text(errno)};
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    return Error{what + ": bind: " + errno_text(errno)};
  }
  if (::listen(fd.get(), static_cast<int>(kMaxClients)) != 0) return Error{what + ": listen: " + errno_text(errno)};
  return std::unique_ptr<LocalCanBus>(new LocalCanBus(std::move(fd), path));
}

LocalCanBus::~LocalCanBus() {
  for (auto& c : clients_) c.reset();
  listener_.reset();
  ::unlink(path_.c_str());
}

std::size_t LocalCanBus::clients() const {
  std::size_t n = 0;
  for (const auto& c : clients_) n += c.valid() ? 1 : 0;
  return n;
}

void LocalCanBus::accept_waiting() {
  for (std::size_t k = 0; k < kMaxClients + 1; ++k) {  // bounded: at most a table's worth per call
    UniqueFd c(::accept4(listener_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
    if (!c.valid()) return;  // EAGAIN: nobody waiting (other errors: try again next call)
    bool placed = false;
    for (auto& slot : clients_) {
      if (!slot.valid()) {
        slot = std::move(c);
        placed = true;
        ++bus_stats_.clients_accepted;
        break;
      }
    }
    if (!placed) ++bus_stats_.clients_refused;  // closed by c's destructor
  }
}

void LocalCanBus::drop(std::size_t client) {
  clients_[client].reset();
  ++bus_stats_.clients_left;
}

dc::SendResult LocalCanBus::send(const can_frame& frame) {
  accept_waiting();
  std::size_t tried = 0;
  std::size_t delivered = 0;
  for (std::size_t k = 0; k < kMaxClients; ++k) {
    if (!clients_[k].valid()) continue;
    ++tried;
    const ssize_t n = ::send(clients_[k].get(), &frame, sizeof(frame), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(sizeof(frame))) {
      ++delivered;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
      ++bus_stats_.client_back_pressure;
    } else {
      drop(k);  // EPIPE / ECONNRESET: the node left
    }
  }
  if (tried > 0 && delivered == 0) {
    ++stats_.back_pressure;
    return dc::SendResult::kBackPressure;
  }
  ++stats_.sent;
  return dc::SendResult::kSent;
}

bool LocalCanBus::read_one(can_frame& frame) {
  for (std::size_t step = 0; step < kMaxClients; ++step) {
    const std::size_t k = (next_client_ + step) % kMaxClients;
    if (!clients_[k].valid()) continue;
    for (int attempt = 0; attempt < 64; ++attempt) {  // bounded: malformed datagrams are skipped in between
      const ssize_t n = ::recv(clients_[k].get(), &frame, sizeof(frame), MSG_DONTWAIT | MSG_TRUNC);
      if (n == 0) {
        drop(k);
        break;
      }
      if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
          ++stats_.receive_errors;
          drop(k);
        }
        break;
      }
      if (n != static_cast<ssize_t>(sizeof(frame))) {
        ++stats_.malformed;
        continue;
      }
      // A bus: what one node sends, the other nodes hear too.
      for (std::size_t other = 0; other < kMaxClients; ++other) {
        if (other == k || !clients_[other].valid()) continue;
        const ssize_t m = ::send(clients_[other].get(), &frame, sizeof(frame), MSG_DONTWAIT | MSG_NOSIGNAL);
        if (m == static_cast<ssize_t>(sizeof(frame))) {
          ++bus_stats_.frames_relayed;
        } else {
          ++bus_stats_.client_back_pressure;
        }
      }
      if ((frame.can_id & CAN_ERR_FLAG) != 0) {
        ++stats_.error_frames;
        continue;
      }
      next_client_ = (k + 1) % kMaxClients;
      return true;
    }
  }
  return false;
}

dc::ReceiveResult LocalCanBus::receive(can_frame& frame, TimeNs& stamp_ns, TimeNs timeout_ns) {
  accept_waiting();
  if (read_one(frame)) {
    stamp_ns = drivers::io::realtime_now_ns();
    ++stats_.received;
    return dc::ReceiveResult::kFrame;
  }
  if (timeout_ns <= 0) return dc::ReceiveResult::kNone;
  std::array<pollfd, kMaxClients + 1> fds{};
  nfds_t n = 0;
  fds[n++] = {listener_.get(), POLLIN, 0};
  for (const auto& c : clients_) {
    if (c.valid()) fds[n++] = {c.get(), POLLIN, 0};
  }
  const int ms = static_cast<int>((timeout_ns + kNsPerMs - 1) / kNsPerMs);
  if (::poll(fds.data(), n, ms) <= 0) return dc::ReceiveResult::kNone;
  accept_waiting();
  if (!read_one(frame)) return dc::ReceiveResult::kNone;
  stamp_ns = drivers::io::realtime_now_ns();
  ++stats_.received;
  return dc::ReceiveResult::kFrame;
}

}  // namespace ballast::sim
