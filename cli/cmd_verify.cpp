// mcverify verify --design design.py --task T [--output certificate.json]: discharges every obligation of a design
// file (synth/certify.h) and writes its certificate, without any designer.
// mcverify run --design design.py --certificate certificate.json --task T [--out DIR] [--robot udp://HOST:PORT
// --key-file K]: the gate, then execution: runs a design on the Simbody plant, or in real time on a network robot
// (bridge/network_robot.h), only when its certificate is certified and checks against the design and the task
// (verify/certificate.h).

#include <iostream>
#include <memory>
#include <cstdint>
#include <optional>

#include "bridge/network_robot.h"
#include "bridge/protocol.h"
#include "cli/command.h"
#include "core/error.h"
#include "core/io.h"
#include "exec/task_run.h"
#include "exec/task_spec.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "verify/certificate.h"
#include "verify/signature.h"

namespace {

using namespace mcv;

struct DesignArgs {
  std::string design, task, certificate, output, out;
  int threads = 0;
  bool json = false;
};

synth::CompiledDesign compile_file(const std::string& path, const exec::TaskSpec& task, synth::CompileContext& ctx,
                                   std::string& text) {
  text = read_text_file(path);
  const synth::Design d = synth::Design::from_canonical_text(text, path);
  ctx = synth::make_compile_context(task);
  try {
    return synth::compile_design(d, ctx);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

cli::RunFn setup_verify(CLI::App& sub) {
  auto a = std::make_shared<DesignArgs>();
  sub.add_option("--design", a->design, "design file (design.py as synthesize writes it)")->required();
  sub.add_option("--task", a->task, "task file (tasks/NAME.yaml)")->required();
  sub.add_option("--output", a->output, "certificate file to write (default: print it)");
  sub.add_option("--threads", a->threads, "worker threads of sampled obligations (0: all cores)");
  sub.add_flag("--json", a->json, "print a JSON summary instead of text (with --output)");
  auto sign_key = std::make_shared<std::string>();  // here, not in DesignArgs: only verify signs
  sub.add_option("--sign-key", *sign_key, "Ed25519 private key file (mcverify keygen): sign the certificate");
  sub.footer(std::string("Compiles the design, discharges the obligations its templates bring (plus interface and "
                         "plant_stability) on the real Simbody plant with the task's sample settings, and writes the "
                         "certificate (signed with --sign-key; a bad key file fails before any work). Exit 0 when "
                         "every obligation is certified, 1 when one is refuted, 3 when one is inconclusive.\n") +
             cli::kExitCodesHelp);
  return [a, sign_key]() -> int {
    if (a->threads < 0) throw InputError("--threads: expected a non-negative number");
    std::optional<verify::SigningKey> key;  // loaded now so that a bad key file fails fast
    if (!sign_key->empty()) key = verify::SigningKey::load(*sign_key);
    const exec::TaskSpec task = exec::load_task_spec(a->task);
    synth::CompileContext ctx;
    std::string text;
    const synth::CompiledDesign compiled = compile_file(a->design, task, ctx, text);
    synth::CertifyOptions o;
    o.threads = a->threads;
    const synth::CertificationOutcome outcome = synth::certify_design(compiled, task, ctx, o);
    const verify::Certificate cert =
        verify::make_certificate(text, read_text_file(a->task), "design file " + a->design, outcome.obligations,
                                 synth::certificate_extra(outcome, task));
    Json cert_json = cert.to_json();
    if (key) verify::sign_certificate(cert_json, *key);
    cli::emit_json(cert_json, a->output);  // stdout, or atomically to --output
    if (!a->output.empty()) {
      if (a->json) {
        Json j = Json::array();
        for (const auto& ob : cert.obligations) j.push_back({{"name", ob.name}, {"status", verify::to_string(ob.status)}});
        cli::emit_json(Json{{"status", verify::to_string(cert.status())}, {"obligations", j}}, "");
      } else {
        for (const auto& ob : cert.obligations)
          std::cout << ob.name << ": " << verify::to_string(ob.status) << ": " << ob.message << "\n";
        std::cout << "certificate: " << verify::to_string(cert.status()) << " -> " << a->output
                  << (key ? ", signed by key " + key->key_id() : "") << "\n";
      }
    }
    return verify::exit_code_of(cert.status());
  };
}

struct RunArgs {
  std::string design, task, certificate, out, trusted_key, robot, key_file;
  bridge::NetworkRobotOptions link;
  int threads = 0;
  std::uint64_t audit_seed = 0;
  bool json = false;
};

// The gate (synth::check_design_certificate); prints why it refused. Returns the design it let through.
// `design_text` is read once by the caller: what the gate checks is what runs and what the robot is told.
std::optional<synth::CompiledDesign> open_gate(const RunArgs& a, const std::string& design_text,
                                               const exec::TaskSpec& task, std::size_t& verified) {
  synth::GateOptions g;
  if (!a.trusted_key.empty()) g.trusted_key = a.trusted_key;
  g.audit.seed = a.audit_seed;
  g.audit.threads = a.threads;
  synth::GateReport report = synth::check_design_certificate(read_json_file(a.certificate), a.certificate,
                                                             design_text, task, read_text_file(a.task), g);
  if (!report.ok()) {
    std::cerr << "mcverify run: the gate refused to run " << a.design << " (nothing was executed):";
    for (const std::string& m : report.check.mismatches) std::cerr << "\n  " << m;
    std::cerr << "\n";
    return std::nullopt;
  }
  verified = report.check.verified.size();
  std::cerr << "gate: signature: " << report.signer << "; audit seed " << report.audit_seed << "\n";
  return std::move(report.compiled);
}

int run_gated(const RunArgs& a);

cli::RunFn setup_run(CLI::App& sub) {
  auto a = std::make_shared<RunArgs>();
  sub.add_option("--design", a->design, "design file (design.py)")->required();
  sub.add_option("--certificate", a->certificate, "its certificate (certificate.json)")->required();
  sub.add_option("--task", a->task, "task file (tasks/NAME.yaml)")->required();
  sub.add_option("--out", a->out, "folder for trajectory.csv (default: nothing written)");
  sub.add_option("--trusted-key", a->trusted_key,
                 "Ed25519 public key file: only a certificate validly signed by this key opens the gate");
  sub.add_option("--threads", a->threads, "worker threads of the gate's audit (0: all cores)");
  sub.add_option("--audit-seed", a->audit_seed,
                 "seed choosing the sampled claims' samples the gate re-simulates (0: drawn at check time)");
  sub.add_flag("--json", a->json, "print the success report as JSON");
  sub.footer(std::string("The gate: the certificate is checked by re-deriving it from the design and the task "
                         "(hashes; the design compiled; every obligation its templates and the task bring present "
                         "and certified; deterministic evidence recomputed; sample counts, confidence and seeds "
                         "enforced; a subset of each sampled claim's samples re-simulated). Otherwise nothing runs "
                         "and the exit is 1. Then the design the gate compiled runs on the Simbody plant for the "
                         "task's duration at its control rate and the success criterion is evaluated: exit 0 when it "
                         "is met. With --robot udp://HOST:PORT --key-file K (docs/robot-protocol.md) the design runs "
                         "in real time on that robot instead, from its measured states: a malformed URL or a missing "
                         "key file is exit 2 before the gate; the robot is contacted only after the gate opened (a "
                         "refused design sends nothing); an unreachable robot, a wrong key or a refused session is "
                         "exit 4 with no command sent; a robot fault (watchdog, limits), a lost link (--robot-timeout) "
                         "or more than --max-deadline-misses late ticks stops the run safely (the robot's damping "
                         "hold, then disconnect) with status robot_fault and exit 1; SIGINT does the same, exit "
                         "130.\n") +
             cli::kExitCodesHelp);
  sub.add_option("--robot", a->robot, "run on the network robot at udp://HOST:PORT (mcverify robot-server)");
  sub.add_option("--key-file", a->key_file, "the robot's shared HMAC-SHA256 key (64 hex digits), with --robot");
  sub.add_option("--robot-timeout", a->link.state_timeout, "s without a robot state before the link is lost")
      ->capture_default_str();
  sub.add_option("--max-deadline-misses", a->link.max_deadline_misses,
                 "deadline misses (late commands, skipped states) that stop the run on the robot")
      ->capture_default_str();
  sub.add_option("--realtime-priority", a->link.realtime_priority,
                 "SCHED_FIFO priority of the control loop on the robot, after the gate (0: off)")
      ->capture_default_str();
  return [a]() -> int { return run_gated(*a); };
}

// The run on the robot the arguments name: the Simbody plant, or the network robot (validated before the gate).
struct RobotTarget {
  std::optional<bridge::RobotUrl> url;
  bridge::Key key{};
  explicit RobotTarget(const RunArgs& a) {
    if (a.robot.empty()) {
      require(a.key_file.empty(), "--key-file: only with --robot");
      return;
    }
    url = bridge::RobotUrl::parse(a.robot);
    require(!a.key_file.empty(), "--robot: needs --key-file (the robot's shared key)");
    key = bridge::load_key_file(a.key_file);
    a.link.validate();
  }
};

exec::RunResult run_on_target(const RobotTarget& target, const std::string& design_text,
                              const synth::CompiledDesign& compiled, const exec::TaskSpec& task, const RunArgs& a,
                              Json& link) {
  if (!target.url) return exec::run_task(*compiled.system, task);
  // The session is opened for the certificate's design_sha256, which the gate checked against this text.
  const bridge::Hash hash = bridge::hash_from_hex(verify::canonical_sha256(design_text));
  bridge::NetworkRobot robot(*target.url, target.key, hash, task, a.link);
  std::cerr << "robot: session open with udp://" << target.url->host << ":" << target.url->port << "\n";
  exec::RunResult r = exec::run(*compiled.system, robot, exec::run_options(task));
  link = robot.stats().to_json();
  return r;
}

int run_gated(const RunArgs& a) {
  if (a.threads < 0) throw InputError("--threads: expected a non-negative number");
  const RobotTarget target(a);  // a malformed URL or a missing key fails before any work
  const exec::TaskSpec task = exec::load_task_spec(a.task);
  std::size_t verified = 0;
  const std::string design_text = read_text_file(a.design);
  const std::optional<synth::CompiledDesign> compiled = open_gate(a, design_text, task, verified);
  if (!compiled) return static_cast<int>(ExitCode::kRefuted);
  Json link;
  const exec::RunResult r = run_on_target(target, design_text, *compiled, task, a, link);
  if (r.trajectory.samples.empty()) {  // the robot stopped before the first tick: nothing to evaluate or write
    std::cerr << "mcverify run: the run stopped before its first tick: " << exec::to_string(r.status) << " ("
              << r.message << ")" << (link.is_null() ? "" : "\nlink: " + link.dump()) << "\n";
    return static_cast<int>(ExitCode::kRefuted);
  }
  const exec::SuccessReport success = exec::evaluate_task(r, task);
  if (!a.out.empty()) {
    make_directories(a.out);
    r.trajectory.write_csv(a.out + "/trajectory.csv");
  }
  const bool ok = success.status == exec::SuccessStatus::kSucceeded;
  if (a.json) {
    Json j = success.to_json();
    j["run_status"] = exec::to_string(r.status);
    if (!link.is_null()) j["link"] = link;
    cli::emit_json(j, "");
  } else {
    std::cout << "gate: certificate re-derived (" << verified << " checks agree); ran " << task.duration << " s"
              << (target.url ? " on the robot at " + a.robot : "") << ": " << exec::to_string(r.status)
              << (r.message.empty() ? "" : " (" + r.message + ")") << "\n";
    if (!link.is_null()) std::cout << "link: " << link.dump() << "\n";
    std::cout << success.summary();
  }
  return ok ? 0 : static_cast<int>(ExitCode::kRefuted);
}

}  // namespace

MCV_REGISTER_COMMAND("verify", "discharge every proof obligation of a design file and write its certificate",
                     setup_verify);
MCV_REGISTER_COMMAND("run", "run a design behind the gate (Simbody plant or --robot): only with a certificate that checks",
                     setup_run);
