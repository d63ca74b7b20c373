// Loopback latency of the robot bridge: the reference balance design (exec/reference_designs.h) run for
// DURATION s at 1 kHz by the executor against an in-process robot-server (bridge/robot_server.h) on 127.0.0.1,
// real UDP, real HMAC, both loops under SCHED_FIFO at PRIORITY (0: ordinary scheduling). Prints one JSON object:
// the client's link counters with the round trip p50 / p99 / max (robot clock: state k sent -> command k
// accepted) and the robot's late ticks, overruns and worst lateness.
//   bridge_bench [DURATION=60] [PRIORITY=10]

#include <cstdlib>
#include <iostream>
#include <thread>

#include "bridge/network_robot.h"
#include "bridge/robot_server.h"
#include "core/io.h"
#include "exec/reference_designs.h"
#include "exec/task_run.h"

int main(int argc, char** argv) {
  using namespace mcv;
  const double duration = argc > 1 ? std::atof(argv[1]) : 60.0;
  const int priority = argc > 2 ? std::atoi(argv[2]) : 10;
  const exec::TaskSpec task = exec::load_task_spec("tasks/balance.yaml");
  bridge::Key key{};
  bridge::random_bytes(key.data(), key.size());
  bridge::ServerOptions so;
  so.sessions = 1;
  so.realtime_priority = priority;
  so.velocity_limit_scale = 1.5;  // the balance transient exceeds Actuator5's URDF limit (docs/robot-protocol.md)
  bridge::RobotServer server(task, key, so);
  std::thread serving([&] { server.serve(); });
  exec::BalanceDesign design = exec::make_balance_design(task);
  bridge::Hash hash{};
  hash.fill(0x42);
  bridge::NetworkRobotOptions no;
  no.realtime_priority = priority;
  no.max_deadline_misses = 1000000;  // count, never stop
  Json out;
  {
    bridge::NetworkRobot robot(bridge::RobotUrl{"127.0.0.1", server.port()}, key, hash, task, no);
    exec::RunOptions ro = exec::run_options(task);
    ro.duration = duration;
    const exec::RunResult r = exec::run(design.system, robot, ro);
    out["run_status"] = exec::to_string(r.status);
    out["message"] = r.message;
    out["link"] = robot.stats().to_json();
  }
  serving.join();
  const bridge::ServerStats s = server.stats();
  out["robot"] = s.sessions.empty() ? Json() : s.sessions.front().to_json();
  out["duration"] = duration;
  out["realtime_priority"] = priority;
  std::cout << out.dump(1) << "\n";
  return 0;
}
