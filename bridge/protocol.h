#pragma once
// The robot bridge's wire protocol, version 1 (docs/robot-protocol.md is the reference; keep the two together).
//
// Every datagram: a 32-byte header, a payload of the header's type, a 32-byte HMAC-SHA256 tag over header and
// payload. All integers and IEEE-754 doubles little-endian, no padding, field by field (encode/decode below).
//   header: "MCVB" | u16 version (1) | u8 type | u8 flags (0) | u64 session | u64 seq | u32 payload bytes | u32 0
// HELLO and WELCOME (the handshake) are authenticated with the shared key; every later message with the session
// key HMAC(shared key, "mcverify-bridge-session-v1" | client nonce | server nonce), so a packet recorded in one
// session fails authentication in any other. Within a session sequence numbers strictly increase in each
// direction; a receiver drops anything not newer than what it has accepted (replay) or outside its window
// (stale).

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"

namespace mcv::bridge {

constexpr std::uint16_t kProtocolVersion = 1;
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kTagBytes = 32;
constexpr std::size_t kMaxDatagramBytes = 1400;  // below any loopback or Ethernet MTU
constexpr int kMaxJoints = 32;                   // bounds nq and n_arm in every message

using Bytes = std::vector<std::uint8_t>;
using Nonce = std::array<std::uint8_t, 16>;
using Hash = std::array<std::uint8_t, 32>;  // SHA-256: the certificate's design_sha256, raw
using Key = std::array<std::uint8_t, 32>;   // HMAC-SHA256 keys: the shared key and session keys

enum class MessageType : std::uint8_t { kHello = 1, kWelcome = 2, kState = 3, kCommand = 4, kBye = 5 };
const char* to_string(MessageType t);

// A datagram that is not a well-formed message of this protocol version (size, magic, version, type, field
// bounds). The receiver counts and drops it.
class ProtocolError : public Error {
 public:
  explicit ProtocolError(const std::string& what) : Error(ExitCode::kService, what) {}
};

struct Header {
  MessageType type = MessageType::kHello;
  std::uint64_t session = 0;
  std::uint64_t seq = 0;
};

// Client -> robot: open a session for one certified design.
struct Hello {
  Nonce client_nonce{};
  Hash design_hash{};
  std::uint32_t nq = 0, n_arm = 0;
  double control_period = 0.0;  // s
};

// Robot -> client: the answer to a Hello (header.session is the new session's id when accepted).
struct Welcome {
  Nonce client_nonce{};  // echoes the Hello's: binds the answer to it
  Nonce server_nonce{};
  bool accepted = false;
  std::uint32_t nq = 0, n_arm = 0;
  double control_period = 0.0;    // s
  double watchdog_timeout = 0.0;  // s
  std::string reason;             // why refused (at most 95 bytes on the wire)
};

enum class RobotStatus : std::uint32_t {
  kRunning = 0,  // commands are applied
  kHolding = 1,  // damping hold with gravity compensation (watchdog, limit, client stop); commands are refused
  kStopped = 2,  // brakes: the robot no longer moves; the session is over
};
const char* to_string(RobotStatus s);

// Robot -> client, once per robot tick (header.seq = the tick number k, robot time k T).
struct State {
  double time = 0.0;  // s
  RobotStatus status = RobotStatus::kRunning;
  bool has_wrench = false;
  std::uint64_t command_seq = 0;  // the latest accepted command (0: none yet)
  double round_trip = -1.0;       // s, from sending state command_seq to accepting its command (-1: none)
  Eigen::VectorXd q, qdot;        // nq: every plant coordinate (arm joints, then object joints)
  Eigen::VectorXd tau;            // n_arm: the torques applied over the period that ended at `time`
  Eigen::Matrix<double, 6, 1> wrench = Eigen::Matrix<double, 6, 1>::Zero();
  std::string reason;             // why holding or stopped (at most 63 bytes on the wire)
};

enum class CommandMode : std::uint32_t {
  kTorque = 0,  // apply tau (clipped to the robot's torque limits) until a newer command
  kHold = 1,    // the robot's own damping hold (the client's safe stop); tau is ignored
};

// Client -> robot (header.seq = the state tick it answers).
struct Command {
  CommandMode mode = CommandMode::kTorque;
  Hash design_hash{};
  Eigen::VectorXd tau;  // n_arm
};

// Encoders: header + payload + tag. Throw ProtocolError when a vector exceeds kMaxJoints.
Bytes encode(const Header& h, const Hello& m, const Key& key);
Bytes encode(const Header& h, const Welcome& m, const Key& key);
Bytes encode(const Header& h, const State& m, const Key& key);
Bytes encode(const Header& h, const Command& m, const Key& key);
Bytes encode_bye(const Header& h, const Key& key);

// The header of a datagram, before authentication (to choose the key). Throws ProtocolError.
Header peek_header(const std::uint8_t* data, std::size_t size);
// True when the datagram's tag is HMAC-SHA256(key, everything before it) (constant-time comparison).
bool authentic(const std::uint8_t* data, std::size_t size, const Key& key);
// Payload decoders of an authentic datagram of that type. Throw ProtocolError.
Hello decode_hello(const std::uint8_t* data, std::size_t size);
Welcome decode_welcome(const std::uint8_t* data, std::size_t size);
State decode_state(const std::uint8_t* data, std::size_t size);
Command decode_command(const std::uint8_t* data, std::size_t size);

Key session_key(const Key& shared, const Nonce& client_nonce, const Nonce& server_nonce);
// Cryptographically random bytes (OpenSSL RAND_bytes). Throws NumericalError when the generator fails.
void random_bytes(std::uint8_t* out, std::size_t n);
// A design hash from the certificate's 64 hex digits. Throws InputError otherwise.
Hash hash_from_hex(const std::string& hex);
std::string to_hex(const std::uint8_t* data, std::size_t n);

// The shared key from a key file: 64 hex digits (32 bytes, e.g. `openssl rand -hex 32 > robot.key`), surrounding
// whitespace ignored. Throws InputError naming the file when it is missing, unreadable or not such a key.
Key load_key_file(const std::string& path);

}  // namespace mcv::bridge
