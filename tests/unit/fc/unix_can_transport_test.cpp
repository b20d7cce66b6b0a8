// DroneCAN frames over a named SOCK_SEQPACKET socket (the HIL rig's bus): whole frames both ways, a
// missing listener named in the error.
#include "fc/unix_can_transport.hpp"

#include <cstring>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::fc {
namespace {

using ::testing::HasSubstr;
namespace can = drivers::dronecan;

// The rig's end: a listener at `path`.
struct Listener {
  int fd = -1;
  explicit Listener(const std::string& path) {
    fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
    EXPECT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)), 0);
    EXPECT_EQ(::listen(fd, 1), 0);
  }
  ~Listener() { ::close(fd); }
};

TEST(UnixSocketCanTransport, CarriesWholeFramesBothWays) {
  test::TempDir dir("can");
  const std::string path = (dir.path() / "bus.sock").string();
  Listener rig(path);
  auto transport = UnixSocketCanTransport::connect(path);
  ASSERT_TRUE(transport.ok()) << transport.error().message;
  const int peer = ::accept(rig.fd, nullptr, nullptr);
  ASSERT_GE(peer, 0);

  can_frame out{};
  out.can_id = 0x1055'5564U | CAN_EFF_FLAG;
  out.can_dlc = 8;
  for (std::uint8_t i = 0; i < 8; ++i) out.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  ASSERT_EQ(transport->send(out), can::SendResult::kSent);
  can_frame seen{};
  ASSERT_EQ(::recv(peer, &seen, sizeof(seen), 0), static_cast<ssize_t>(sizeof(seen)));
  EXPECT_EQ(seen.can_id, out.can_id);
  EXPECT_EQ(std::memcmp(seen.data, out.data, 8), 0);

  can_frame back = out;
  back.can_id = 0x0123'4567U | CAN_EFF_FLAG;
  ASSERT_EQ(::send(peer, &back, sizeof(back), 0), static_cast<ssize_t>(sizeof(back)));
  can_frame in{};
  TimeNs stamp = 0;
  ASSERT_EQ(transport->receive(in, stamp, 500 * kNsPerMs), can::ReceiveResult::kFrame);
  EXPECT_EQ(in.can_id, back.can_id);
  EXPECT_EQ(transport->stats().sent, 1U);
  EXPECT_EQ(transport->stats().received, 1U);
  ::close(peer);
}

TEST(UnixSocketCanTransport, MissingListenerIsNamedInTheError) {
  test::TempDir dir("can");
  const std::string path = (dir.path() / "nobody.sock").string();
  auto transport = UnixSocketCanTransport::connect(path);
  ASSERT_FALSE(transport.ok());
  EXPECT_THAT(transport.error().message, HasSubstr("dronecan local socket " + path + ": connect:"));
  EXPECT_THAT(transport.error().message, HasSubstr("HIL rig"));
}

TEST(UnixSocketCanTransport, RefusesAPathTooLongForAUnixSocket) {
  auto transport = UnixSocketCanTransport::connect("/tmp/" + std::string(200, 'x'));
  ASSERT_FALSE(transport.ok());
  EXPECT_THAT(transport.error().message, HasSubstr("the path must be 1..107 characters"));
}

}  // namespace
}  // namespace ballast::fc
