#pragma once
// A robot behind the bridge protocol (bridge/protocol.h) as an exec::Robot: the executor's loop runs against it
// in real time, paced by the robot's state messages (the robot is the clock, as with the vendors' 1 kHz
// interfaces). Per tick: measurements() waits for the next state (the newest when several queued: the older
// ones are skipped ticks), builds the design's measurements from the measured q, qdot (and wrench) with a local
// kinematic model of the same plant (models::Plant of the task's spec, never integrated), and advance() sends
// the command answering that state, carrying the session's design hash.
//
// Counted: deadline misses (a command sent more than one period after its state arrived, and every skipped
// state), states lost (gaps in the robot's tick numbers that were not skipped here), the round trip the robot
// measures (state sent -> its command accepted) and reports back. The run ends with a RobotFault (and a safe
// stop) when the robot reports holding or stopped, when no state arrives within state_timeout, or when the
// deadline misses exceed max_deadline_misses. stop(): a HOLD command (the robot's damping hold), then BYE.

#include <memory>
#include <string>
#include <vector>

#include "bridge/protocol.h"
#include "core/io.h"
#include "exec/robot_interface.h"
#include "exec/task_spec.h"

namespace mcv::bridge {

// "udp://HOST:PORT" (HOST an IPv4 address or localhost, PORT 1..65535). Throws InputError naming --robot.
struct RobotUrl {
  std::string host;
  int port = 0;
  static RobotUrl parse(const std::string& url);
};

struct NetworkRobotOptions {
  double handshake_timeout = 1.0;  // s per HELLO attempt
  int handshake_attempts = 3;
  double state_timeout = 0.2;      // s without a state before the link counts as lost
  long max_deadline_misses = 100;  // over the run; more ends it (RobotFault)
  int realtime_priority = 0;       // SCHED_FIFO of the constructing thread while connected (bridge/udp.h); 0: off
  void validate() const;           // throws InputError naming the field
};

struct LinkStats {
  long states = 0;            // states used (one per tick)
  long skipped = 0;           // states that arrived while the loop was late (deadline misses)
  long lost = 0;              // tick numbers never received
  long late_commands = 0;     // commands sent more than one period after their state arrived (deadline misses)
  long commands_sent = 0;
  long stale_states = 0;      // authentic but not newer than the last (replayed or reordered): dropped
  long bad_datagrams = 0;     // unauthentic or malformed: dropped
  double max_compute = 0.0;   // s, state received -> command sent
  std::vector<double> round_trips;  // s, as the robot measured them, one per newly accepted command
  long deadline_misses() const { return skipped + late_commands; }
  Json to_json() const;       // counters and round-trip p50 / p99 / max
};

class NetworkRobot : public exec::Robot {
 public:
  // Opens a session for the design (its certificate's design_sha256) with the robot at `url`, and waits for its
  // first state. Throws InputError for options, ServiceError when the robot does not answer the handshake
  // (unreachable, wrong key: nothing but HELLO datagrams were sent), refuses it, or sends no first state.
  NetworkRobot(const RobotUrl& url, const Key& key, const Hash& design_hash, const exec::TaskSpec& task,
               const NetworkRobotOptions& options = {});
  ~NetworkRobot() override;

  const std::vector<std::string>& joint_names() const override;
  int n_arm() const override;
  double time() const override;
  Eigen::VectorXd q() const override;
  Eigen::VectorXd qdot() const override;
  void measurements(models::Measurements& y) override;
  void advance(const Eigen::VectorXd& tau, double t_end) override;
  void stop() noexcept override;

  const LinkStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Percentile (0..100) of `v` by nearest rank; 0 for an empty vector.
double percentile(std::vector<double> v, double p);

}  // namespace mcv::bridge
