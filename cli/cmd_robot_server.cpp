// mcverify robot-server --task T --port P --key-file K: the loopback robot (bridge/robot_server.h), the task's
// Simbody plant in real time behind the authenticated UDP protocol of docs/robot-protocol.md.

#include <iostream>
#include <memory>
#include <sstream>

#include "bridge/protocol.h"
#include "bridge/robot_server.h"
#include "cli/command.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "exec/task_spec.h"

namespace {

using namespace mcv;

struct ServerArgs {
  std::string task, key_file;
  bridge::ServerOptions server;
  bool json = false;
};

const char* const kHelp = R"(A loopback robot for `mcverify run --robot udp://HOST:PORT`: the task's plant (Simbody) at its initial state,
stepped in real time at the task's control rate while a session is open, one session at a time. Robot-side safety:
only authentic commands (HMAC-SHA256 with the key file's key) that are newer than every accepted one, answer a
recent state and carry the design hash the session was opened with are applied; torques are clipped to the effort
limits; a joint over its velocity limit, no valid command for --watchdog-timeout, or the client's stop put the robot
into a damping hold with gravity compensation for --hold-time, then the brakes. --latency, --jitter, --loss and
--outage-* emulate a network (both directions, seeded by --seed). Binds 127.0.0.1 unless --host says otherwise.
Prints "robot-server: listening on udp://HOST:PORT" on stderr when ready (--port 0: a free port), and at exit a
summary of every datagram received (by type, before authentication), every rejection and every session
(late ticks, overruns: ticks that started more than half a period late, why it ended) on stdout (--json: JSON).
The key file holds 64 hex digits: `openssl rand -hex 32 > robot.key`.
Exit codes: 0 served (--sessions reached); 2 bad input (task, key file, options); 4 the port cannot be bound;
            130 interrupted (SIGINT/SIGTERM; the summary is still printed).)";

void print_summary(const bridge::ServerStats& s, bool json) {
  if (json) return cli::emit_json(s.to_json(), "");
  std::cout << "received: " << s.hellos << " hello, " << s.commands << " command, " << s.byes << " bye\n"
            << "accepted commands: " << s.accepted << "; rejected: " << s.bad_auth << " unauthentic, " << s.replayed
            << " replayed, " << s.stale << " stale, " << s.wrong_design << " for another design, " << s.malformed
            << " malformed, " << s.no_session << " without a session, " << s.refused_hold << " while holding\n";
  for (const auto& r : s.sessions)
    std::cout << "session (design " << r.design_hash.substr(0, 16) << "): " << r.ticks << " ticks, " << r.late_ticks
              << " late, " << r.overruns << " overruns (worst " << r.max_lateness * 1e3 << " ms late); ended: "
              << r.end_reason << "\n";
}

cli::RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<ServerArgs>();
  bridge::ServerOptions& o = a->server;
  o.port = 5005;
  sub.add_option("--task", a->task, "task file (tasks/NAME.yaml): the plant served")->required();
  sub.add_option("--key-file", a->key_file, "shared HMAC-SHA256 key (64 hex digits)")->required();
  sub.add_option("--port", o.port, "UDP port (0: any free port)")->capture_default_str();
  sub.add_option("--host", o.host, "address to bind")->capture_default_str();
  sub.add_option("--watchdog-timeout", o.watchdog_timeout, "s without a valid command before the hold")->capture_default_str();
  sub.add_option("--hold-time", o.hold_time, "s of damping hold before the brakes")->capture_default_str();
  sub.add_option("--hold-damping", o.hold_damping, "fraction of the arm's velocity the hold removes per tick, (0, 1)")->capture_default_str();
  sub.add_option("--velocity-limit-scale", o.velocity_limit_scale,
                 "the velocity-limit hold trips at this multiple of the URDF limits")
      ->capture_default_str();
  sub.add_option("--latency", o.latency, "emulated one-way delay, s, each direction")->capture_default_str();
  sub.add_option("--jitter", o.jitter, "emulated extra delay U(0, jitter), s")->capture_default_str();
  sub.add_option("--loss", o.loss, "emulated loss probability per datagram")->capture_default_str();
  sub.add_option("--outage-start", o.outage_start, "robot time (s) of an emulated outage (< 0: none)")->capture_default_str();
  sub.add_option("--outage-duration", o.outage_duration, "its length, s")->capture_default_str();
  sub.add_option("--seed", o.seed, "seed of the emulated network")->capture_default_str();
  sub.add_option("--realtime-priority", o.realtime_priority, "SCHED_FIFO priority of the robot loop (0: off)")
      ->capture_default_str();
  sub.add_option("--sessions", o.sessions, "exit after this many sessions (0: serve until interrupted)")->capture_default_str();
  sub.add_flag("--json", a->json, "summary as JSON on stdout");
  sub.footer(kHelp);
  return [a]() -> int {
    const bridge::Key key = bridge::load_key_file(a->key_file);
    const exec::TaskSpec task = exec::load_task_spec(a->task);
    bridge::RobotServer server(task, key, a->server);
    std::ostringstream ready;  // one write: a reader of stderr never sees half the line
    ready << "robot-server: listening on udp://" << a->server.host << ":" << server.port() << " (task " << task.name
          << ", " << task.control_rate << " Hz)\n";
    std::cerr << ready.str() << std::flush;
    server.serve();
    print_summary(server.stats(), a->json);
    std::cout.flush();
    return interrupt_requested() ? kInterruptedExitCode : 0;
  };
}

}  // namespace

MCV_REGISTER_COMMAND("robot-server", "a loopback robot: the task's plant in real time behind the bridge protocol",
                     setup);
