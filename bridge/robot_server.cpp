#include "bridge/robot_server.h"

#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <cstdio>
#include <sstream>

#include "bridge/udp.h"
#include "core/interrupt.h"
#include "models/plant.h"

namespace mcv::bridge {

void ServerOptions::validate() const {
  auto positive = [](double v, const char* name) {
    require(std::isfinite(v) && v > 0.0, std::string(name) + ": expected a positive number of seconds");
  };
  positive(watchdog_timeout, "watchdog_timeout");
  positive(hold_time, "hold_time");
  positive(linger, "linger");
  positive(start_timeout, "start_timeout");
  require(hold_damping > 0.0 && hold_damping < 1.0, "hold_damping: expected a fraction in (0, 1)");
  require(command_window > 0.0 && command_window < 1.0, "command_window: expected a fraction in (0, 1)");
  require(std::isfinite(velocity_limit_scale) && velocity_limit_scale > 0.0,
          "velocity_limit_scale: expected a positive factor");
  require(max_command_age >= 1, "max_command_age: expected at least 1 tick");
  require(std::isfinite(latency) && latency >= 0.0 && latency <= 1.0, "latency: expected 0 .. 1 s");
  require(std::isfinite(jitter) && jitter >= 0.0 && jitter <= 1.0, "jitter: expected 0 .. 1 s");
  require(loss >= 0.0 && loss < 1.0, "loss: expected a probability in [0, 1)");
  require(std::isfinite(outage_duration) && outage_duration >= 0.0, "outage_duration: expected >= 0 s");
  require(sessions >= 0, "sessions: expected a non-negative count");
}

Json SessionRecord::to_json() const {
  return {{"design_sha256", design_hash}, {"ticks", ticks},       {"late_ticks", late_ticks},
          {"overruns", overruns},         {"max_lateness", max_lateness}, {"max_step_time", max_step_time},
          {"end_reason", end_reason},     {"watchdog", watchdog}};
}

Json ServerStats::to_json() const {
  Json s = Json::array();
  for (const auto& r : sessions) s.push_back(r.to_json());
  return {{"received", {{"hello", hellos}, {"command", commands}, {"bye", byes}}},
          {"rejected",
           {{"malformed", malformed},
            {"bad_auth", bad_auth},
            {"no_session", no_session},
            {"replayed", replayed},
            {"stale", stale},
            {"wrong_design", wrong_design},
            {"while_holding", refused_hold}}},
          {"accepted_commands", accepted},
          {"refused_sessions", refused_sessions},
          {"states_sent", states_sent},
          {"emulated_drops", {{"in", dropped_in}, {"out", dropped_out}}},
          {"torque_clipped_ticks", torque_clipped},
          {"sessions", s}};
}

namespace {

struct Packet {
  Bytes bytes;
  sockaddr_in peer{};
  bool outgoing = false;
};

}  // namespace

struct RobotServer::Impl {
  const exec::TaskSpec task;
  const Key key;
  const ServerOptions o;
  const double T;
  UdpSocket socket;
  std::atomic<bool> stop{false};
  mutable std::mutex mutex;  // guards stats
  ServerStats stats;
  std::mt19937_64 rng;
  std::multimap<double, Packet> delayed;  // release time -> packet

  // The session.
  struct Session {
    std::uint64_t id = 0;
    Key key{};
    Hash design{};
    Nonce client_nonce{};
    sockaddr_in peer{};
    std::optional<std::uint64_t> last_rx_seq;  // newest authentic datagram's seq
    std::optional<std::uint64_t> command_seq;  // the newest accepted command
    Eigen::VectorXd tau;                       // its torques
    long last_accept_tick = 0;
    double round_trip = -1.0;
    RobotStatus status = RobotStatus::kRunning;
    std::string reason;
    long hold_start = 0, stop_tick = 0;
    bool over = false;
    SessionRecord record;
  };
  std::optional<Session> session;
  std::unique_ptr<models::Plant> plant;
  Eigen::VectorXd applied_tau;
  long tick = 0;
  std::vector<double> state_sent;  // wall time state k was sent, ring of max_command_age + 1

  Impl(const exec::TaskSpec& t, const Key& k, const ServerOptions& opt)
      : task(t), key(k), o(opt), T(t.control_period()), rng(opt.seed) {
    o.validate();
    socket.bind(Endpoint::parse(o.host, o.port, "robot-server --host/--port"));
    plant = std::make_unique<models::Plant>(task.plant_spec());
    state_sent.assign(static_cast<std::size_t>(o.max_command_age) + 1, 0.0);
  }

  template <class F>
  void count(F f) {
    std::lock_guard<std::mutex> lock(mutex);
    f(stats);
  }

  double robot_time() const { return static_cast<double>(tick) * T; }
  bool in_outage() const {
    return o.outage_start >= 0.0 && robot_time() >= o.outage_start &&
           robot_time() < o.outage_start + o.outage_duration;
  }
  // The emulated network: true when the datagram is lost; otherwise its release time.
  bool lose(double& release) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double draw = u(rng), delay = o.latency + o.jitter * u(rng);
    release = now() + delay;
    return in_outage() || draw < o.loss;
  }

  void send(Bytes b, const sockaddr_in& to) {
    double release = 0.0;
    if (lose(release)) return count([](ServerStats& s) { ++s.dropped_out; });
    if (release <= now()) return void(socket.send(b, &to));
    delayed.emplace(release, Packet{std::move(b), to, true});
  }

  // Everything that arrived or fell due, until `deadline` or until `done()` holds.
  template <class Done>
  void pump_until(double deadline, Done done) {
    std::uint8_t buf[kMaxDatagramBytes];
    for (;;) {
      while (!delayed.empty() && delayed.begin()->first <= now()) {
        Packet p = std::move(delayed.begin()->second);
        delayed.erase(delayed.begin());
        if (p.outgoing) socket.send(p.bytes, &p.peer);
        else handle(p.bytes.data(), p.bytes.size(), p.peer);
      }
      if (done() || now() >= deadline || stop_requested()) return;
      const double wake = delayed.empty() ? deadline : std::min(deadline, delayed.begin()->first);
      sockaddr_in from{};
      const int n = socket.receive(buf, wake, &from);
      if (n <= 0) continue;
      double release = 0.0;
      if (lose(release)) {
        count([](ServerStats& s) { ++s.dropped_in; });
        continue;
      }
      if (release <= now()) handle(buf, static_cast<std::size_t>(n), from);
      else delayed.emplace(release, Packet{Bytes(buf, buf + n), from, false});
    }
  }

  bool stop_requested() const { return stop.load() || interrupt_requested(); }

  void handle(const std::uint8_t* d, std::size_t n, const sockaddr_in& from) {
    Header h;
    try {
      h = peek_header(d, n);
    } catch (const ProtocolError&) {
      return count([](ServerStats& s) { ++s.malformed; });
    }
    count([&](ServerStats& s) {
      if (h.type == MessageType::kHello) ++s.hellos;
      if (h.type == MessageType::kCommand) ++s.commands;
      if (h.type == MessageType::kBye) ++s.byes;
    });
    try {
      if (h.type == MessageType::kHello) return handle_hello(d, n, from);
      if (h.type == MessageType::kCommand || h.type == MessageType::kBye) return handle_session_message(h, d, n);
      count([](ServerStats& s) { ++s.malformed; });  // a client never sends states or welcomes
    } catch (const ProtocolError&) {
      count([](ServerStats& s) { ++s.malformed; });
    }
  }

  void refuse(const Hello& m, const sockaddr_in& from, const std::string& why) {
    count([](ServerStats& s) { ++s.refused_sessions; });
    Welcome w;
    w.client_nonce = m.client_nonce;
    w.accepted = false;
    w.reason = why;
    send(encode(Header{MessageType::kWelcome, 0, 0}, w, key), from);
  }

  void handle_hello(const std::uint8_t* d, std::size_t n, const sockaddr_in& from) {
    if (!authentic(d, n, key)) return count([](ServerStats& s) { ++s.bad_auth; });
    const Hello m = decode_hello(d, n);
    if (session) {
      if (m.client_nonce == session->client_nonce) return;  // a retransmitted hello of this session
      return refuse(m, from, "busy: another session is open");
    }
    const int nq = plant->nq(), n_arm = plant->n_arm();
    if (static_cast<int>(m.nq) != nq || static_cast<int>(m.n_arm) != n_arm ||
        std::abs(m.control_period - T) > 1e-12) {
      std::ostringstream why;
      why << "this robot has nq " << nq << ", n_arm " << n_arm << ", period " << T << " s";
      return refuse(m, from, why.str());
    }
    open_session(m, from);
  }

  void open_session(const Hello& m, const sockaddr_in& from) {
    Session s;
    random_bytes(reinterpret_cast<std::uint8_t*>(&s.id), sizeof s.id);
    s.id |= 1;  // never 0, the handshake's session
    Nonce server_nonce{};
    random_bytes(server_nonce.data(), server_nonce.size());
    s.key = session_key(key, m.client_nonce, server_nonce);
    s.design = m.design_hash;
    s.client_nonce = m.client_nonce;
    s.peer = from;
    s.record.design_hash = to_hex(m.design_hash.data(), m.design_hash.size());
    plant = std::make_unique<models::Plant>(task.plant_spec());
    task.apply_initial_state(*plant);
    applied_tau = Eigen::VectorXd::Zero(plant->n_arm());
    tick = 0;
    session = std::move(s);
    Welcome w;
    w.client_nonce = m.client_nonce;
    w.server_nonce = server_nonce;
    w.accepted = true;
    w.nq = static_cast<std::uint32_t>(plant->nq());
    w.n_arm = static_cast<std::uint32_t>(plant->n_arm());
    w.control_period = T;
    w.watchdog_timeout = o.watchdog_timeout;
    send(encode(Header{MessageType::kWelcome, session->id, 0}, w, key), from);
  }

  void hold(const std::string& why, bool watchdog = false) {
    Session& s = *session;
    if (s.status != RobotStatus::kRunning) return;
    s.status = RobotStatus::kHolding;
    s.reason = why;
    s.hold_start = tick;
    s.record.end_reason = why;
    s.record.watchdog = watchdog;
  }

  void handle_session_message(const Header& h, const std::uint8_t* d, std::size_t n) {
    if (!session || h.session != session->id) {
      // Either no session or another one's: it cannot be authentic with this session's key.
      return count([&](ServerStats& st) { session ? ++st.bad_auth : ++st.no_session; });
    }
    Session& s = *session;
    if (!authentic(d, n, s.key)) return count([](ServerStats& st) { ++st.bad_auth; });
    if (s.last_rx_seq && h.seq <= *s.last_rx_seq) return count([](ServerStats& st) { ++st.replayed; });
    s.last_rx_seq = h.seq;
    if (h.type == MessageType::kBye) return hold("client disconnected");
    const Command c = decode_command(d, n);
    if (c.design_hash != s.design) return count([](ServerStats& st) { ++st.wrong_design; });
    if (c.mode == CommandMode::kHold) return hold("client requested a stop");
    const long seq = static_cast<long>(h.seq);
    if (seq > tick || tick - seq > o.max_command_age) return count([](ServerStats& st) { ++st.stale; });
    if (c.tau.size() != plant->n_arm() || !c.tau.allFinite()) return count([](ServerStats& st) { ++st.malformed; });
    if (s.status != RobotStatus::kRunning) return count([](ServerStats& st) { ++st.refused_hold; });
    s.command_seq = h.seq;
    s.tau = c.tau;
    s.last_accept_tick = tick;
    s.round_trip = now() - state_sent[h.seq % state_sent.size()];
    count([](ServerStats& st) { ++st.accepted; });
  }

  void send_state() {
    Session& s = *session;
    State m;
    m.time = robot_time();
    m.status = s.status;
    m.command_seq = s.command_seq.value_or(0);
    m.round_trip = s.round_trip;
    m.q = plant->q();
    m.qdot = plant->qdot();
    m.tau = applied_tau;
    m.has_wrench = plant->spec().options.weld_end_effector;
    if (m.has_wrench) m.wrench = plant->measurements().ee_wrench;
    m.reason = s.reason;
    state_sent[static_cast<std::size_t>(tick) % state_sent.size()] = now();
    send(encode(Header{MessageType::kState, s.id, static_cast<std::uint64_t>(tick)}, m, s.key), s.peer);
    count([](ServerStats& st) { ++st.states_sent; });
  }

  // Gravity compensation minus damping scaled by the arm's inertia: tau = g(q) - (c / T) M_arm qdot_arm takes a
  // fraction c of the arm's velocity away per tick, stable under zero-order hold for any c in (0, 1) (a fixed
  // gain is not: the wrist's inertia is small enough that D T / I > 2 for D of a few N m s/rad).
  Eigen::VectorXd hold_torques() const {
    const int n = plant->n_arm();
    const Eigen::MatrixXd M = plant->mass_matrix().topLeftCorner(n, n);
    return plant->gravity_forces().head(n) - (o.hold_damping / T) * M * plant->qdot().head(n);
  }

  // The torques of tick `tick`, clipped to the effort limits.
  Eigen::VectorXd choose_torques() {
    Session& s = *session;
    if (s.status == RobotStatus::kRunning && static_cast<double>(tick - s.last_accept_tick) * T > o.watchdog_timeout) {
      std::ostringstream why;
      why << "watchdog: no valid command for " << o.watchdog_timeout * 1e3 << " ms";
      hold(why.str(), true);
    }
    if (s.status == RobotStatus::kHolding && static_cast<double>(tick - s.hold_start) * T >= o.hold_time) {
      s.status = RobotStatus::kStopped;
      s.stop_tick = tick;
    }
    Eigen::VectorXd tau = s.status == RobotStatus::kRunning && s.command_seq ? s.tau : hold_torques();
    const Eigen::VectorXd lim = plant->effort_limits();
    const Eigen::VectorXd clipped = tau.cwiseMax(-lim).cwiseMin(lim);
    if (clipped != tau) count([](ServerStats& st) { ++st.torque_clipped; });
    return clipped;
  }

  void check_velocity_limits() {
    const Eigen::VectorXd qdot = plant->qdot();
    for (const auto& j : plant->joints()) {
      if (!j.actuated || std::abs(qdot[j.index]) <= o.velocity_limit_scale * j.velocity_limit) continue;
      std::ostringstream why;
      why << "velocity limit: " << j.name << " at " << qdot[j.index] << " rad/s";  // fits the 63-byte reason
      hold(why.str());
      return;
    }
  }

  void step_plant() {
    Session& s = *session;
    applied_tau = choose_torques();
    const double t_end = static_cast<double>(tick + 1) * T;
    if (s.status == RobotStatus::kStopped) {  // brakes: nothing moves
      plant->set_qdot(Eigen::VectorXd::Zero(plant->nq()));
      plant->set_time(t_end);
      if (static_cast<double>(tick - s.stop_tick) * T >= o.linger) s.over = true;
      return;
    }
    const double t0 = now();
    try {
      plant->advance(applied_tau, t_end);
    } catch (const NumericalError& e) {
      hold(std::string("plant integrator failure: ") + e.what());
      s.status = RobotStatus::kStopped;
      s.stop_tick = tick;
    }
    s.record.max_step_time = std::max(s.record.max_step_time, now() - t0);
    check_velocity_limits();
  }

  void run_tick(double w0) {
    Session& s = *session;
    const double wk = w0 + static_cast<double>(tick) * T;
    pump_until(wk, [] { return false; });
    const double late = now() - wk;
    s.record.max_lateness = std::max(s.record.max_lateness, late);
    if (late > 0.5 * T) ++s.record.overruns;
    send_state();
    const auto answered = [&] { return s.command_seq && static_cast<long>(*s.command_seq) >= tick; };
    pump_until(wk + o.command_window * T, [&] { return answered() || s.status != RobotStatus::kRunning; });
    if (s.status == RobotStatus::kRunning && !answered()) ++s.record.late_ticks;
    step_plant();
    ++s.record.ticks;
    ++tick;
  }

  // The robot's clock starts with the first command: until then state 0 is repeated every 10 ms (the arm held
  // by the brakes, as a real arm before its controller starts), for at most start_timeout.
  bool start_session() {
    Session& s = *session;
    const double give_up = now() + o.start_timeout;
    while (!s.command_seq && s.status == RobotStatus::kRunning && now() < give_up && !stop_requested()) {
      send_state();
      pump_until(now() + 0.01, [&] { return s.command_seq.has_value() || s.status != RobotStatus::kRunning; });
    }
    if (s.command_seq) return true;
    s.record.end_reason = s.record.end_reason.empty() ? "no command within the start timeout" : s.record.end_reason;
    return false;
  }

  void run_session() {
    if (start_session()) {
      const double w0 = now();
      step_plant();  // tick 0, with the command that started the clock
      ++session->record.ticks;
      ++tick;
      while (!session->over && !stop_requested()) run_tick(w0);
    }
    if (session->record.end_reason.empty()) session->record.end_reason = "server stopped";
    count([&](ServerStats& st) { st.sessions.push_back(session->record); });
    session.reset();
    delayed.clear();
  }

  bool enough_sessions() {
    std::lock_guard<std::mutex> lock(mutex);
    return o.sessions > 0 && static_cast<int>(stats.sessions.size()) >= o.sessions;
  }

  void serve() {
    const RealtimeScope rt(o.realtime_priority);
    if (!rt.ok()) std::fprintf(stderr, "robot-server: warning: %s; running at ordinary priority\n", rt.why().c_str());
    while (!stop_requested() && !enough_sessions()) {
      if (!session) {
        pump_until(now() + 0.01, [&] { return session.has_value(); });
        continue;
      }
      run_session();
    }
  }
};

RobotServer::RobotServer(const exec::TaskSpec& task, const Key& key, const ServerOptions& options)
    : impl_(std::make_unique<Impl>(task, key, options)) {}
RobotServer::~RobotServer() = default;
int RobotServer::port() const { return impl_->socket.local_port(); }
void RobotServer::serve() { impl_->serve(); }
void RobotServer::request_stop() { impl_->stop.store(true); }
ServerStats RobotServer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace mcv::bridge
