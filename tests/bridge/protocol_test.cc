// The wire protocol: encodings round-trip bit-exactly, any altered byte or other key fails authentication,
// session keys depend on both nonces, and key files and robot URLs are validated with messages that say why.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "bridge/network_robot.h"
#include "bridge/protocol.h"
#include "core/io.h"

namespace {

using namespace mcv::bridge;

Key key_of(std::uint8_t fill) {
  Key k{};
  k.fill(fill);
  return k;
}

State sample_state() {
  State s;
  s.time = 0.123;
  s.status = RobotStatus::kHolding;
  s.command_seq = 41;
  s.round_trip = 2.5e-4;
  s.q = Eigen::VectorXd::LinSpaced(8, -1.0, 1.0 / 3.0);
  s.qdot = Eigen::VectorXd::Constant(8, std::nextafter(1.0, 2.0));
  s.tau = Eigen::VectorXd::LinSpaced(7, 0.1, 7.7);
  s.has_wrench = true;
  s.wrench << 1, 2, 3, 4, 5, 6;
  s.reason = "watchdog: no valid command for 20 ms";
  return s;
}

TEST(Protocol, StateRoundTripsBitExactly) {
  const Key k = key_of(7);
  const State s = sample_state();
  const Bytes b = encode(Header{MessageType::kState, 99, 42}, s, k);
  ASSERT_TRUE(authentic(b.data(), b.size(), k));
  const Header h = peek_header(b.data(), b.size());
  EXPECT_EQ(h.type, MessageType::kState);
  EXPECT_EQ(h.session, 99u);
  EXPECT_EQ(h.seq, 42u);
  const State d = decode_state(b.data(), b.size());
  EXPECT_EQ(d.time, s.time);
  EXPECT_EQ(d.status, s.status);
  EXPECT_EQ(d.command_seq, s.command_seq);
  EXPECT_EQ(d.round_trip, s.round_trip);
  EXPECT_EQ(d.q, s.q);  // exact: doubles travel as their IEEE-754 bits
  EXPECT_EQ(d.qdot, s.qdot);
  EXPECT_EQ(d.tau, s.tau);
  EXPECT_TRUE(d.has_wrench);
  EXPECT_EQ(d.wrench, s.wrench);
  EXPECT_EQ(d.reason, s.reason);
}

TEST(Protocol, CommandAndHelloRoundTrip) {
  const Key k = key_of(3);
  Command c;
  c.mode = CommandMode::kTorque;
  c.design_hash = hash_from_hex(std::string(64, 'a'));
  c.tau = Eigen::VectorXd::LinSpaced(7, -9.0, 9.0);
  const Bytes b = encode(Header{MessageType::kCommand, 5, 6}, c, k);
  const Command d = decode_command(b.data(), b.size());
  EXPECT_EQ(d.mode, c.mode);
  EXPECT_EQ(d.design_hash, c.design_hash);
  EXPECT_EQ(d.tau, c.tau);
  Hello h;
  h.client_nonce.fill(9);
  h.nq = 8;
  h.n_arm = 7;
  h.control_period = 1e-3;
  const Bytes hb = encode(Header{MessageType::kHello, 0, 0}, h, k);
  const Hello dh = decode_hello(hb.data(), hb.size());
  EXPECT_EQ(dh.client_nonce, h.client_nonce);
  EXPECT_EQ(dh.nq, 8u);
  EXPECT_EQ(dh.control_period, 1e-3);
}

TEST(Protocol, EveryAlteredByteAndAnotherKeyFailAuthentication) {
  const Key k = key_of(1);
  const Bytes b = encode(Header{MessageType::kState, 1, 2}, sample_state(), k);
  EXPECT_FALSE(authentic(b.data(), b.size(), key_of(2)));
  for (std::size_t i = 0; i < b.size(); ++i) {
    Bytes t = b;
    t[i] ^= 0x01;
    EXPECT_FALSE(authentic(t.data(), t.size(), k)) << "byte " << i;
  }
}

TEST(Protocol, MalformedDatagramsAreProtocolErrors) {
  const Key k = key_of(1);
  Bytes b = encode(Header{MessageType::kState, 1, 2}, sample_state(), k);
  EXPECT_THROW(peek_header(b.data(), 10), ProtocolError);
  Bytes wrong_version = b;
  wrong_version[4] = 2;
  EXPECT_THROW(peek_header(wrong_version.data(), wrong_version.size()), ProtocolError);
  Bytes truncated(b.begin(), b.end() - 8);
  EXPECT_THROW(peek_header(truncated.data(), truncated.size()), ProtocolError);  // payload size disagrees
  EXPECT_THROW(decode_command(b.data(), b.size()), ProtocolError);               // a state, not a command
}

TEST(Protocol, SessionKeysDependOnBothNonces) {
  Nonce a{}, b{};
  a.fill(1);
  b.fill(2);
  const Key shared = key_of(5);
  EXPECT_NE(session_key(shared, a, b), session_key(shared, b, a));
  EXPECT_NE(session_key(shared, a, b), session_key(shared, a, a));
  EXPECT_NE(session_key(shared, a, b), session_key(key_of(6), a, b));
  EXPECT_EQ(session_key(shared, a, b), session_key(shared, a, b));
}

TEST(Protocol, KeyFilesAreValidated) {
  const auto dir = std::filesystem::temp_directory_path() / ("mcv_bridge_keys_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.key").string(), bad = (dir / "bad.key").string();
  mcv::write_file_atomic(good, std::string(64, 'f') + "\n");
  mcv::write_file_atomic(bad, "not a key\n");
  EXPECT_EQ(load_key_file(good), key_of(0xff));
  try {
    load_key_file(bad);
    ADD_FAILURE() << "a malformed key file was accepted";
  } catch (const mcv::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected one line of 64 hex digits"), std::string::npos) << e.what();
  }
  try {
    load_key_file((dir / "missing.key").string());
    ADD_FAILURE() << "a missing key file was accepted";
  } catch (const mcv::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Protocol, RobotUrlsAreValidated) {
  const RobotUrl u = RobotUrl::parse("udp://127.0.0.1:5005");
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 5005);
  for (const char* bad : {"tcp://127.0.0.1:5005", "udp://127.0.0.1", "udp://:5005", "udp://127.0.0.1:0",
                          "udp://127.0.0.1:70000", "udp://127.0.0.1:50x5", "udp://robot.example:5005"}) {
    EXPECT_THROW(RobotUrl::parse(bad), mcv::InputError) << bad;
  }
}

}  // namespace
