// The loopback robot's safety, in-process on 127.0.0.1 with a hand-driven client speaking the raw protocol: a
// replayed command, a command for another design, a HELLO under the wrong key and a command recorded in an earlier
// session are rejected (and counted); a client that falls silent trips the watchdog, which holds and then stops
// the robot. Waits are bounded by generous timeouts (a loaded 2-core machine), never asserted.

#include <gtest/gtest.h>

#include <thread>

#include "bridge/protocol.h"
#include "bridge/robot_server.h"
#include "bridge/udp.h"
#include "exec/task_spec.h"

namespace {

using namespace mcv::bridge;

constexpr const char* kTask = "tests/synth/data/balance_quick.yaml";

Key key_of(std::uint8_t fill) {
  Key k{};
  k.fill(fill);
  return k;
}

// A server on its own thread, stopped and joined at scope exit.
struct ServerThread {
  mcv::exec::TaskSpec task = mcv::exec::load_task_spec(kTask);
  RobotServer server;
  std::thread thread;
  explicit ServerThread(const ServerOptions& o) : server(task, key_of(1), o), thread([this] { server.serve(); }) {}
  ~ServerThread() {
    server.request_stop();
    thread.join();
  }
};

// The protocol by hand: what a client (or an attacker on the network) can send.
struct RawClient {
  UdpSocket socket;
  Key shared;
  Key key{};
  std::uint64_t session = 0;
  Hash design{};
  Nonce nonce{};
  std::uint64_t last_state = 0;

  RawClient(int port, const Key& k) : shared(k) {
    socket.connect(Endpoint::parse("127.0.0.1", port, "test"));
    design.fill(0xab);
    random_bytes(nonce.data(), nonce.size());
  }
  bool open(double timeout = 10.0) {
    Hello h;
    h.client_nonce = nonce;
    h.design_hash = design;
    h.nq = 8;
    h.n_arm = 7;
    h.control_period = 1e-3;
    socket.send(encode(Header{MessageType::kHello, 0, 0}, h, shared));
    std::uint8_t buf[kMaxDatagramBytes];
    const double end = now() + timeout;
    for (int n; (n = socket.receive(buf, end)) != 0;) {
      if (n < 0 || !authentic(buf, static_cast<std::size_t>(n), shared)) continue;
      const Welcome w = decode_welcome(buf, static_cast<std::size_t>(n));
      if (w.client_nonce != nonce || !w.accepted) continue;
      session = peek_header(buf, static_cast<std::size_t>(n)).session;
      key = session_key(shared, nonce, w.server_nonce);
      return true;
    }
    return false;
  }
  // The next authentic state (its tick in last_state); false at the timeout.
  bool state(State& s, double timeout = 10.0) {
    std::uint8_t buf[kMaxDatagramBytes];
    const double end = now() + timeout;
    for (int n; (n = socket.receive(buf, end)) != 0;) {
      if (n < 0 || !authentic(buf, static_cast<std::size_t>(n), key)) continue;
      last_state = peek_header(buf, static_cast<std::size_t>(n)).seq;
      s = decode_state(buf, static_cast<std::size_t>(n));
      return true;
    }
    return false;
  }
  Bytes command(std::uint64_t seq, const Hash& hash) const {
    Command c;
    c.design_hash = hash;
    c.tau = Eigen::VectorXd::Zero(7);
    return encode(Header{MessageType::kCommand, session, seq}, c, key);
  }
};

// Polls the server's counters until `ready` holds (bounded; a synchronisation, not a timing assertion).
template <class F>
bool eventually(const RobotServer& server, F ready) {
  const double end = now() + 20.0;
  while (now() < end) {
    if (ready(server.stats())) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

ServerOptions relaxed() {
  ServerOptions o;
  o.watchdog_timeout = 5.0;  // the hand-driven client answers rarely; only the watchdog test wants it short
  return o;
}

TEST(RobotServer, ReplayedCommandIsRejected) {
  ServerThread st(relaxed());
  RawClient c(st.server.port(), key_of(1));
  ASSERT_TRUE(c.open());
  State s;
  ASSERT_TRUE(c.state(s));
  const Bytes first = c.command(c.last_state, c.design);
  c.socket.send(first);
  ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.accepted == 1; }));
  c.socket.send(first);  // the same bytes again: authentic, but not newer
  ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.replayed == 1; }));
  EXPECT_EQ(st.server.stats().accepted, 1);
}

TEST(RobotServer, CommandForAnotherDesignIsRejected) {
  ServerThread st(relaxed());
  RawClient c(st.server.port(), key_of(1));
  ASSERT_TRUE(c.open());
  State s;
  ASSERT_TRUE(c.state(s));
  Hash other = c.design;
  other[0] ^= 1;
  c.socket.send(c.command(c.last_state, other));
  ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.wrong_design == 1; }));
  EXPECT_EQ(st.server.stats().accepted, 0);
}

TEST(RobotServer, WrongKeyGetsNoSession) {
  ServerThread st(relaxed());
  RawClient c(st.server.port(), key_of(2));
  EXPECT_FALSE(c.open(0.5));
  ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.bad_auth >= 1; }));
  EXPECT_EQ(st.server.stats().accepted, 0);
  EXPECT_TRUE(st.server.stats().sessions.empty());
}

TEST(RobotServer, CommandRecordedInOneSessionFailsInTheNext) {
  ServerOptions o = relaxed();
  o.hold_time = 0.01;
  o.linger = 0.01;
  ServerThread st(o);
  Bytes recorded;
  {
    RawClient c(st.server.port(), key_of(1));
    ASSERT_TRUE(c.open());
    State s;
    ASSERT_TRUE(c.state(s));
    recorded = c.command(c.last_state, c.design);
    c.socket.send(recorded);
    ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.accepted == 1; }));
    c.socket.send(encode_bye(Header{MessageType::kBye, c.session, c.last_state + 1}, c.key));
    ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.sessions.size() == 1; }));
  }
  RawClient next(st.server.port(), key_of(1));
  ASSERT_TRUE(next.open());
  State s;
  ASSERT_TRUE(next.state(s));
  const long before = st.server.stats().bad_auth;
  next.socket.send(recorded);
  ASSERT_TRUE(eventually(st.server, [&](const ServerStats& x) { return x.bad_auth == before + 1; }));
  EXPECT_EQ(st.server.stats().accepted, 1);
}

TEST(RobotServer, SilentClientTripsTheWatchdogThenTheBrakes) {
  ServerOptions o;
  o.watchdog_timeout = 0.02;
  o.hold_time = 0.05;
  ServerThread st(o);
  RawClient c(st.server.port(), key_of(1));
  ASSERT_TRUE(c.open());
  State s;
  ASSERT_TRUE(c.state(s));
  c.socket.send(c.command(c.last_state, c.design));  // starts the clock, then nothing more
  bool held = false, stopped = false;
  while (!stopped && c.state(s)) {
    held = held || s.status == RobotStatus::kHolding;
    stopped = s.status == RobotStatus::kStopped;
  }
  EXPECT_TRUE(held);
  EXPECT_TRUE(stopped);
  EXPECT_NE(s.reason.find("watchdog"), std::string::npos) << s.reason;
  EXPECT_EQ(s.qdot.norm(), 0.0);  // brakes: nothing moves
  ASSERT_TRUE(eventually(st.server, [](const ServerStats& x) { return x.sessions.size() == 1; }));
  EXPECT_TRUE(st.server.stats().sessions[0].watchdog);
}

}  // namespace
