#pragma once
// The loopback robot (`mcverify robot-server`): a task's Simbody plant run in real time at the task's control
// rate behind the bridge protocol (bridge/protocol.h, docs/robot-protocol.md), with the robot-side safety a real
// arm's low-level interface has, and emulated network faults for tests.
//
// One session at a time. A HELLO authenticated with the shared key opens a session (the plant reset to the
// task's initial state, time 0); state 0 is repeated until the first command answers it (at most
// start_timeout), and from that command on (wall time W_0) the robot ticks in real time: at W_k = W_0 + k T it
// sends state k,
// waits for the command answering state k until W_k + command_window T, then applies the newest accepted
// command over [k T, (k + 1) T] (zero-order hold; the previous one when the tick's command is late: a late
// tick) and integrates the plant. A tick that starts more than T / 2 after W_k is an overrun, counted and
// reported, never hidden by slowing robot time down.
//
// Safety (robot side, whatever the client does):
//   - commands must be authentic (session key), newer than every accepted one (replay), answer a state at most
//     max_command_age ticks old (stale), and carry the design hash the session was opened with (other designs'
//     commands are refused and counted);
//   - torques are clipped to the arm's effort limits; an arm joint faster than its velocity limit, a watchdog
//     (no accepted command for watchdog_timeout), a HOLD command or a BYE put the robot into a hold: gravity
//     compensation minus damping (hold_damping of the velocity per tick) for hold_time, during which commands are refused; then the brakes
//     (kStopped: the plant no longer moves) and the session ends after a short linger of stopped states.
//   - before the first accepted command the robot holds with the same damping torques.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bridge/protocol.h"
#include "core/io.h"
#include "exec/task_spec.h"

namespace mcv::bridge {

struct ServerOptions {
  std::string host = "127.0.0.1";  // loopback by default: nothing off this machine reaches the robot
  int port = 0;                    // 0: any free port (port() tells which)
  double watchdog_timeout = 0.02;  // s without an accepted command before the hold
  double hold_time = 0.5;          // s of damping hold before the brakes
  double hold_damping = 0.05;      // fraction of the arm's joint velocity the hold removes per tick, (0, 1)
  double command_window = 0.8;     // fraction of the period the robot waits for a tick's command
  int max_command_age = 20;        // ticks
  double velocity_limit_scale = 1.0;  // the hold trips at this multiple of each arm joint's URDF velocity limit
  double start_timeout = 5.0;      // s a new session waits for its first command (the clock starts with it)
  double linger = 0.1;             // s of stopped states after the brakes, so that the client hears of them
  // Emulated network, both directions, seeded: a one-way delay of latency + U(0, jitter) per datagram, each
  // datagram lost with probability loss, and every datagram lost while robot time is in
  // [outage_start, outage_start + outage_duration) (outage_start < 0: none).
  double latency = 0.0, jitter = 0.0, loss = 0.0;
  double outage_start = -1.0, outage_duration = 0.0;
  std::uint64_t seed = 1;
  int realtime_priority = 0;  // SCHED_FIFO priority of serve()'s thread (bridge/udp.h RealtimeScope); 0: off
  int sessions = 0;  // serve() returns after this many sessions ended (0: until stopped or interrupted)
  // Throws InputError naming the first invalid field.
  void validate() const;
};

// One session's record.
struct SessionRecord {
  std::string design_hash;  // hex
  long ticks = 0;
  long late_ticks = 0;      // ticks whose command had not arrived by the window (the previous one was held)
  long overruns = 0;        // ticks that started more than T / 2 late
  double max_lateness = 0.0;  // s
  double max_step_time = 0.0; // s, plant integration of one tick
  std::string end_reason;   // why the hold began ("client disconnected", "watchdog: ...", "velocity limit: ...")
  bool watchdog = false;    // the watchdog stopped it
  Json to_json() const;
};

struct ServerStats {
  // Datagrams as received, by header type, before authentication (what left the client).
  long hellos = 0, commands = 0, byes = 0;
  long malformed = 0, bad_auth = 0, no_session = 0, replayed = 0, stale = 0, wrong_design = 0, refused_hold = 0;
  long accepted = 0, states_sent = 0, dropped_in = 0, dropped_out = 0, torque_clipped = 0;
  long refused_sessions = 0;
  std::vector<SessionRecord> sessions;
  Json to_json() const;
};

class RobotServer {
 public:
  // Binds the socket (throws ServiceError when it cannot) and builds the plant of the task. Throws InputError
  // for invalid options.
  RobotServer(const exec::TaskSpec& task, const Key& key, const ServerOptions& options);
  ~RobotServer();
  int port() const;
  // Serves until request_stop(), an interrupt (core/interrupt.h) or options.sessions sessions. Returns normally
  // in every case; a session in progress when stopped ends with a hold that is not waited for.
  void serve();
  void request_stop();  // thread-safe
  // Copies of the counters, thread-safe (updated as the server runs).
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcv::bridge
