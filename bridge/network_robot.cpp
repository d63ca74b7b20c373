#include "bridge/network_robot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "bridge/udp.h"
#include "models/plant.h"

namespace mcv::bridge {

RobotUrl RobotUrl::parse(const std::string& url) {
  const std::string scheme = "udp://";
  const auto bad = [&](const std::string& why) {
    return InputError("--robot \"" + url + "\": " + why + " (expected udp://HOST:PORT, e.g. udp://127.0.0.1:5005)");
  };
  if (url.rfind(scheme, 0) != 0) throw bad("the scheme must be udp://");
  const std::string rest = url.substr(scheme.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) throw bad("missing HOST or :PORT");
  RobotUrl u;
  u.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    throw bad("the port must be a number");
  u.port = std::stoi(port);
  if (u.port < 1 || u.port > 65535) throw bad("the port must lie in 1..65535");
  Endpoint::parse(u.host, u.port, "--robot \"" + url + "\"");  // validates the host
  return u;
}

void NetworkRobotOptions::validate() const {
  require(std::isfinite(handshake_timeout) && handshake_timeout > 0.0, "handshake_timeout: expected > 0 s");
  require(handshake_attempts >= 1, "handshake_attempts: expected at least 1");
  require(std::isfinite(state_timeout) && state_timeout > 0.0, "--robot-timeout: expected a positive number of s");
  require(max_deadline_misses >= 0, "--max-deadline-misses: expected a non-negative count");
  require(realtime_priority >= 0 && realtime_priority <= 99, "--realtime-priority: expected 0 (off) or 1..99");
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

Json LinkStats::to_json() const {
  return {{"states", states},
          {"deadline_misses", deadline_misses()},
          {"skipped_states", skipped},
          {"late_commands", late_commands},
          {"lost_states", lost},
          {"commands_sent", commands_sent},
          {"stale_states", stale_states},
          {"bad_datagrams", bad_datagrams},
          {"max_compute", max_compute},
          {"round_trip",
           {{"count", round_trips.size()},
            {"p50", percentile(round_trips, 50)},
            {"p99", percentile(round_trips, 99)},
            {"max", percentile(round_trips, 100)}}}};
}

struct NetworkRobot::Impl {
  const NetworkRobotOptions o;
  const Key shared;
  const Hash design;
  const double T;
  UdpSocket socket;
  Endpoint peer;
  std::unique_ptr<RealtimeScope> realtime;
  Key key{};  // session key
  std::uint64_t session = 0;
  models::Plant model;  // kinematics only: set to each measured state, never advanced
  std::vector<std::string> names;
  State current;
  std::uint64_t current_seq = 0;
  bool fresh = false;      // `current` not yet handed to the executor
  bool have_state = false;
  double received_at = 0.0;
  std::uint64_t last_command_seq = 0, last_acknowledged = 0;
  bool stopped = false;
  LinkStats stats;

  Impl(const RobotUrl& url, const Key& k, const Hash& h, const exec::TaskSpec& task, const NetworkRobotOptions& opt)
      : o(opt), shared(k), design(h), T(task.control_period()), peer(Endpoint::parse(url.host, url.port, "--robot")),
        model(task.plant_spec()) {
    o.validate();
    realtime = std::make_unique<RealtimeScope>(o.realtime_priority);
    if (!realtime->ok()) std::fprintf(stderr, "robot: warning: %s; running at ordinary priority\n", realtime->why().c_str());
    for (const auto& j : model.joints()) names.push_back(j.name);
    socket.connect(peer);
    handshake();
    if (!receive_state(now() + std::max(o.state_timeout, 1.0)))
      throw ServiceError("robot at udp://" + peer.to_string() + " opened the session but sent no state");
  }

  std::string where() const { return "robot at udp://" + peer.to_string(); }

  void handshake() {
    Hello hello;
    random_bytes(hello.client_nonce.data(), hello.client_nonce.size());
    hello.design_hash = design;
    hello.nq = static_cast<std::uint32_t>(model.nq());
    hello.n_arm = static_cast<std::uint32_t>(model.n_arm());
    hello.control_period = T;
    const Bytes packet = encode(Header{MessageType::kHello, 0, 0}, hello, shared);
    std::uint8_t buf[kMaxDatagramBytes];
    bool refused_port = false;
    for (int attempt = 0; attempt < o.handshake_attempts; ++attempt) {
      socket.send(packet);
      const double deadline = now() + o.handshake_timeout;
      for (;;) {
        const int n = socket.receive(buf, deadline);
        if (n == 0) break;
        if (n == -2) {
          refused_port = true;
          break;
        }
        if (accept_welcome(buf, static_cast<std::size_t>(n), hello)) return;
      }
    }
    std::ostringstream m;
    m << where() << " did not answer the handshake (" << o.handshake_attempts << " x " << o.handshake_timeout
      << " s): " << (refused_port ? "nothing listens on that port" : "no authentic answer (is it running, with the same key?)")
      << "; no command was sent";
    throw ServiceError(m.str());
  }

  bool accept_welcome(const std::uint8_t* d, std::size_t n, const Hello& hello) {
    try {
      const Header h = peek_header(d, n);
      if (h.type != MessageType::kWelcome || !authentic(d, n, shared)) return false;
      const Welcome w = decode_welcome(d, n);
      if (w.client_nonce != hello.client_nonce) return false;  // an answer to another hello (a replay)
      if (!w.accepted) throw ServiceError(where() + " refused the session: " + w.reason);
      session = h.session;
      key = session_key(shared, hello.client_nonce, w.server_nonce);
      return true;
    } catch (const ProtocolError&) {
      return false;
    }
  }

  // Takes one datagram; true when it is a new state of this session (then `current` holds it).
  bool take(const std::uint8_t* d, std::size_t n) {
    try {
      const Header h = peek_header(d, n);
      if (h.type != MessageType::kState || h.session != session || !authentic(d, n, key)) {
        ++stats.bad_datagrams;
        return false;
      }
      if (have_state && h.seq <= current_seq) {
        ++stats.stale_states;
        return false;
      }
      State s = decode_state(d, n);
      if (s.q.size() != model.nq() || s.tau.size() != model.n_arm() || !s.q.allFinite() || !s.qdot.allFinite()) {
        ++stats.bad_datagrams;
        return false;
      }
      if (have_state && h.seq > current_seq + 1) stats.lost += static_cast<long>(h.seq - current_seq - 1);
      current = std::move(s);
      current_seq = h.seq;
      have_state = true;
      return true;
    } catch (const ProtocolError&) {
      ++stats.bad_datagrams;
      return false;
    }
  }

  // Waits for a new state until `deadline`, then drains the queue to the newest. False at the deadline.
  bool receive_state(double deadline) {
    std::uint8_t buf[kMaxDatagramBytes];
    bool got = false;
    while (!got) {
      const int n = socket.receive(buf, deadline);
      if (n == 0) return false;
      if (n > 0) got = take(buf, static_cast<std::size_t>(n));
    }
    for (int n; (n = socket.receive(buf, 0.0)) != 0;) {
      if (n > 0 && take(buf, static_cast<std::size_t>(n))) ++stats.skipped;  // the previous one: never answered
    }
    received_at = now();
    fresh = true;
    if (current.command_seq > last_acknowledged && current.round_trip >= 0.0) {
      last_acknowledged = current.command_seq;
      stats.round_trips.push_back(current.round_trip);
    }
    return true;
  }

  void check_budget() const {
    if (stats.deadline_misses() > o.max_deadline_misses)
      throw exec::RobotFault("missed-deadline budget exceeded: " + std::to_string(stats.deadline_misses()) +
                             " deadline misses > " + std::to_string(o.max_deadline_misses));
  }

  void measurements(models::Measurements& y) {
    if (!fresh && !receive_state(now() + o.state_timeout)) {
      std::ostringstream m;
      m << "no state from the " << where() << " for " << o.state_timeout * 1e3 << " ms (link lost)";
      throw exec::RobotFault(m.str());
    }
    fresh = false;
    ++stats.states;
    if (current.status != RobotStatus::kRunning)
      throw exec::RobotFault(std::string("the robot is ") + to_string(current.status) + ": " + current.reason);
    check_budget();
    model.set_time(current.time);
    model.set_state(current.q, current.qdot);
    model.set_applied_torques(current.tau);
    model.measurements(y);
    if (current.has_wrench) y.ee_wrench = current.wrench;
  }

  void send_command(CommandMode mode, const Eigen::VectorXd& tau, std::uint64_t seq) {
    Command c;
    c.mode = mode;
    c.design_hash = design;
    c.tau = tau;
    socket.send(encode(Header{MessageType::kCommand, session, seq}, c, key));
    last_command_seq = seq;
  }

  void advance(const Eigen::VectorXd& tau) {
    require(tau.size() == model.n_arm() && tau.allFinite(),
            "network robot: expected " + std::to_string(model.n_arm()) + " finite torques");
    send_command(CommandMode::kTorque, tau, current_seq);
    ++stats.commands_sent;
    const double compute = now() - received_at;
    stats.max_compute = std::max(stats.max_compute, compute);
    if (compute > T) ++stats.late_commands;
    check_budget();
  }

  void stop() {
    if (stopped || session == 0) return;
    stopped = true;
    // Each twice with increasing sequence numbers: a lost datagram must not leave the robot commanded (its
    // watchdog would still catch it).
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.n_arm());
    std::uint64_t seq = std::max(last_command_seq, current_seq) + 1;
    send_command(CommandMode::kHold, zero, seq++);
    send_command(CommandMode::kHold, zero, seq++);
    socket.send(encode_bye(Header{MessageType::kBye, session, seq++}, key));
    socket.send(encode_bye(Header{MessageType::kBye, session, seq++}, key));
  }
};

NetworkRobot::NetworkRobot(const RobotUrl& url, const Key& key, const Hash& design_hash, const exec::TaskSpec& task,
                           const NetworkRobotOptions& options)
    : impl_(std::make_unique<Impl>(url, key, design_hash, task, options)) {}
NetworkRobot::~NetworkRobot() { stop(); }
const std::vector<std::string>& NetworkRobot::joint_names() const { return impl_->names; }
int NetworkRobot::n_arm() const { return impl_->model.n_arm(); }
double NetworkRobot::time() const { return impl_->current.time; }
Eigen::VectorXd NetworkRobot::q() const { return impl_->current.q; }
Eigen::VectorXd NetworkRobot::qdot() const { return impl_->current.qdot; }
void NetworkRobot::measurements(models::Measurements& y) { impl_->measurements(y); }
void NetworkRobot::advance(const Eigen::VectorXd& tau, double) { impl_->advance(tau); }
void NetworkRobot::stop() noexcept {
  try {
    impl_->stop();
  } catch (...) {  // stop() must not throw; the robot's watchdog covers a stop that could not be sent
  }
}
const LinkStats& NetworkRobot::stats() const { return impl_->stats; }

}  // namespace mcv::bridge
