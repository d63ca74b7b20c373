#include "bridge/protocol.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "core/io.h"

namespace mcv::bridge {
namespace {

constexpr std::uint8_t kMagic[4] = {'M', 'C', 'V', 'B'};
constexpr std::size_t kWelcomeReasonBytes = 96;
constexpr std::size_t kStateReasonBytes = 64;

// Little-endian writer: every field explicitly, so the layout is the same on every host and compiler.
class Writer {
 public:
  void u8(std::uint8_t v) { b_.push_back(v); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void f64(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, 8);
    put(u, 8);
  }
  void raw(const std::uint8_t* p, std::size_t n) { b_.insert(b_.end(), p, p + n); }
  void text(const std::string& s, std::size_t n) {  // fixed-size field, zero-padded, truncated
    for (std::size_t i = 0; i < n; ++i) b_.push_back(i < s.size() && i + 1 < n ? static_cast<std::uint8_t>(s[i]) : 0);
  }
  void vec(const Eigen::VectorXd& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) f64(v[i]);
  }
  Bytes& bytes() { return b_; }

 private:
  void put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  Bytes b_;
};

class Reader {
 public:
  Reader(const std::uint8_t* p, std::size_t n, const char* what) : p_(p), n_(n), what_(what) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::uint64_t u64() { return get(8); }
  double f64() {
    const std::uint64_t u = get(8);
    double v;
    std::memcpy(&v, &u, 8);
    return v;
  }
  template <std::size_t N>
  void raw(std::array<std::uint8_t, N>& out) {
    need(N);
    std::memcpy(out.data(), p_ + at_, N);
    at_ += N;
  }
  std::string text(std::size_t n) {
    need(n);
    std::string s(reinterpret_cast<const char*>(p_ + at_), n);
    at_ += n;
    return s.substr(0, s.find('\0'));
  }
  Eigen::VectorXd vec(std::uint32_t n) {
    Eigen::VectorXd v(n);
    for (std::uint32_t i = 0; i < n; ++i) v[i] = f64();
    return v;
  }
  void end() const {
    if (at_ != n_) throw ProtocolError(std::string(what_) + ": " + std::to_string(n_ - at_) + " trailing bytes");
  }

 private:
  void need(std::size_t k) const {
    if (at_ + k > n_) throw ProtocolError(std::string(what_) + ": truncated payload");
  }
  std::uint64_t get(int k) {
    need(static_cast<std::size_t>(k));
    std::uint64_t v = 0;
    for (int i = 0; i < k; ++i) v |= static_cast<std::uint64_t>(p_[at_ + i]) << (8 * i);
    at_ += static_cast<std::size_t>(k);
    return v;
  }
  const std::uint8_t* p_;
  std::size_t n_, at_ = 0;
  const char* what_;
};

std::array<std::uint8_t, 32> hmac(const Key& key, const std::uint8_t* data, std::size_t n) {
  std::array<std::uint8_t, 32> tag{};
  unsigned int len = 0;
  if (!HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data, n, tag.data(), &len) || len != 32)
    throw NumericalError("HMAC-SHA256 failed (OpenSSL)");
  return tag;
}

std::uint32_t joints(Eigen::Index n, const char* what) {
  if (n < 0 || n > kMaxJoints)
    throw ProtocolError(std::string(what) + ": " + std::to_string(n) + " joints, at most " +
                        std::to_string(kMaxJoints));
  return static_cast<std::uint32_t>(n);
}

std::uint32_t checked_joints(std::uint32_t n, const char* what) { return joints(static_cast<Eigen::Index>(n), what); }

// Header, payload, then the tag over both.
Bytes seal(const Header& h, Writer& payload, const Key& key) {
  Writer w;
  w.raw(kMagic, 4);
  w.u16(kProtocolVersion);
  w.u8(static_cast<std::uint8_t>(h.type));
  w.u8(0);
  w.u64(h.session);
  w.u64(h.seq);
  w.u32(static_cast<std::uint32_t>(payload.bytes().size()));
  w.u32(0);
  w.raw(payload.bytes().data(), payload.bytes().size());
  const auto tag = hmac(key, w.bytes().data(), w.bytes().size());
  w.raw(tag.data(), tag.size());
  if (w.bytes().size() > kMaxDatagramBytes) throw ProtocolError("message larger than a datagram");
  return std::move(w.bytes());
}

Reader payload(const std::uint8_t* data, std::size_t size, MessageType type, const char* what) {
  const Header h = peek_header(data, size);
  if (h.type != type) throw ProtocolError(std::string(what) + ": wrong message type");
  return Reader(data + kHeaderBytes, size - kHeaderBytes - kTagBytes, what);
}

}  // namespace

const char* to_string(MessageType t) {
  switch (t) {
    case MessageType::kHello: return "hello";
    case MessageType::kWelcome: return "welcome";
    case MessageType::kState: return "state";
    case MessageType::kCommand: return "command";
    case MessageType::kBye: return "bye";
  }
  return "unknown";
}

const char* to_string(RobotStatus s) {
  switch (s) {
    case RobotStatus::kRunning: return "running";
    case RobotStatus::kHolding: return "holding";
    case RobotStatus::kStopped: return "stopped";
  }
  return "unknown";
}

Bytes encode(const Header& h, const Hello& m, const Key& key) {
  Writer w;
  w.raw(m.client_nonce.data(), m.client_nonce.size());
  w.raw(m.design_hash.data(), m.design_hash.size());
  w.u32(m.nq);
  w.u32(m.n_arm);
  w.f64(m.control_period);
  return seal(h, w, key);
}

Bytes encode(const Header& h, const Welcome& m, const Key& key) {
  Writer w;
  w.raw(m.client_nonce.data(), m.client_nonce.size());
  w.raw(m.server_nonce.data(), m.server_nonce.size());
  w.u32(m.accepted ? 1 : 0);
  w.u32(m.nq);
  w.u32(m.n_arm);
  w.f64(m.control_period);
  w.f64(m.watchdog_timeout);
  w.text(m.reason, kWelcomeReasonBytes);
  return seal(h, w, key);
}

Bytes encode(const Header& h, const State& m, const Key& key) {
  if (m.q.size() != m.qdot.size()) throw ProtocolError("state: q and qdot differ in size");
  Writer w;
  w.f64(m.time);
  w.u32(static_cast<std::uint32_t>(m.status));
  w.u32(m.has_wrench ? 1 : 0);
  w.u64(m.command_seq);
  w.f64(m.round_trip);
  w.u32(joints(m.q.size(), "state"));
  w.u32(joints(m.tau.size(), "state"));
  w.vec(m.q);
  w.vec(m.qdot);
  w.vec(m.tau);
  w.vec(m.wrench);
  w.text(m.reason, kStateReasonBytes);
  return seal(h, w, key);
}

Bytes encode(const Header& h, const Command& m, const Key& key) {
  Writer w;
  w.u32(static_cast<std::uint32_t>(m.mode));
  w.u32(joints(m.tau.size(), "command"));
  w.raw(m.design_hash.data(), m.design_hash.size());
  w.vec(m.tau);
  return seal(h, w, key);
}

Bytes encode_bye(const Header& h, const Key& key) {
  Writer w;
  return seal(h, w, key);
}

Header peek_header(const std::uint8_t* data, std::size_t size) {
  if (size < kHeaderBytes + kTagBytes) throw ProtocolError("datagram of " + std::to_string(size) + " bytes: too short");
  if (std::memcmp(data, kMagic, 4) != 0) throw ProtocolError("not an mcverify bridge datagram (magic)");
  Reader r(data + 4, kHeaderBytes - 4, "header");
  const std::uint16_t version = r.u16();
  if (version != kProtocolVersion)
    throw ProtocolError("protocol version " + std::to_string(version) + ", expected " +
                        std::to_string(kProtocolVersion));
  const std::uint8_t type = r.u8();
  if (type < 1 || type > 5) throw ProtocolError("unknown message type " + std::to_string(type));
  r.u8();
  Header h;
  h.type = static_cast<MessageType>(type);
  h.session = r.u64();
  h.seq = r.u64();
  if (r.u32() != size - kHeaderBytes - kTagBytes) throw ProtocolError("payload size disagrees with the datagram");
  return h;
}

bool authentic(const std::uint8_t* data, std::size_t size, const Key& key) {
  if (size < kHeaderBytes + kTagBytes) return false;
  const auto tag = hmac(key, data, size - kTagBytes);
  return CRYPTO_memcmp(tag.data(), data + size - kTagBytes, kTagBytes) == 0;
}

Hello decode_hello(const std::uint8_t* data, std::size_t size) {
  Reader r = payload(data, size, MessageType::kHello, "hello");
  Hello m;
  r.raw(m.client_nonce);
  r.raw(m.design_hash);
  m.nq = checked_joints(r.u32(), "hello");
  m.n_arm = checked_joints(r.u32(), "hello");
  m.control_period = r.f64();
  r.end();
  return m;
}

Welcome decode_welcome(const std::uint8_t* data, std::size_t size) {
  Reader r = payload(data, size, MessageType::kWelcome, "welcome");
  Welcome m;
  r.raw(m.client_nonce);
  r.raw(m.server_nonce);
  m.accepted = r.u32() == 1;
  m.nq = checked_joints(r.u32(), "welcome");
  m.n_arm = checked_joints(r.u32(), "welcome");
  m.control_period = r.f64();
  m.watchdog_timeout = r.f64();
  m.reason = r.text(kWelcomeReasonBytes);
  r.end();
  return m;
}

State decode_state(const std::uint8_t* data, std::size_t size) {
  Reader r = payload(data, size, MessageType::kState, "state");
  State m;
  m.time = r.f64();
  const std::uint32_t status = r.u32();
  if (status > 2) throw ProtocolError("state: unknown robot status " + std::to_string(status));
  m.status = static_cast<RobotStatus>(status);
  m.has_wrench = r.u32() == 1;
  m.command_seq = r.u64();
  m.round_trip = r.f64();
  const std::uint32_t nq = checked_joints(r.u32(), "state"), n_arm = checked_joints(r.u32(), "state");
  m.q = r.vec(nq);
  m.qdot = r.vec(nq);
  m.tau = r.vec(n_arm);
  m.wrench = r.vec(6);
  m.reason = r.text(kStateReasonBytes);
  r.end();
  return m;
}

Command decode_command(const std::uint8_t* data, std::size_t size) {
  Reader r = payload(data, size, MessageType::kCommand, "command");
  Command m;
  const std::uint32_t mode = r.u32();
  if (mode > 1) throw ProtocolError("command: unknown mode " + std::to_string(mode));
  m.mode = static_cast<CommandMode>(mode);
  const std::uint32_t n = checked_joints(r.u32(), "command");
  r.raw(m.design_hash);
  m.tau = r.vec(n);
  r.end();
  return m;
}

Key session_key(const Key& shared, const Nonce& client_nonce, const Nonce& server_nonce) {
  static const char kLabel[] = "mcverify-bridge-session-v1";
  Bytes msg(kLabel, kLabel + sizeof(kLabel) - 1);
  msg.insert(msg.end(), client_nonce.begin(), client_nonce.end());
  msg.insert(msg.end(), server_nonce.begin(), server_nonce.end());
  return hmac(shared, msg.data(), msg.size());
}

void random_bytes(std::uint8_t* out, std::size_t n) {
  if (RAND_bytes(out, static_cast<int>(n)) != 1) throw NumericalError("RAND_bytes failed (OpenSSL)");
}

namespace {

bool parse_hex(const std::string& hex, std::uint8_t* out, std::size_t n) {
  if (hex.size() != 2 * n) return false;
  for (std::size_t i = 0; i < n; ++i) {
    int v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(hex[2 * i + k])));
      const int d = (c >= '0' && c <= '9') ? c - '0' : (c >= 'a' && c <= 'f') ? c - 'a' + 10 : -1;
      if (d < 0) return false;
      v = 16 * v + d;
    }
    out[i] = static_cast<std::uint8_t>(v);
  }
  return true;
}

}  // namespace

Hash hash_from_hex(const std::string& hex) {
  Hash h{};
  if (!parse_hex(hex, h.data(), h.size()))
    throw InputError("design hash: expected 64 hex digits (SHA-256), got \"" + hex + "\"");
  return h;
}

std::string to_hex(const std::uint8_t* data, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += d[data[i] >> 4];
    s += d[data[i] & 15];
  }
  return s;
}

Key load_key_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError("key file " + path + ": no such file");
  std::string text = read_text_file(path);
  const auto first = text.find_first_not_of(" \t\r\n"), last = text.find_last_not_of(" \t\r\n");
  text = first == std::string::npos ? "" : text.substr(first, last - first + 1);
  Key k{};
  if (!parse_hex(text, k.data(), k.size()))
    throw InputError("key file " + path + ": expected one line of 64 hex digits (a 32-byte HMAC-SHA256 key, e.g. "
                     "`openssl rand -hex 32 > " + path + "`)");
  return k;
}

}  // namespace mcv::bridge
