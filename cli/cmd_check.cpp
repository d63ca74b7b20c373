// mcverify check CERT [--design D --task T] [--trusted-key K]: re-verifies a certificate. With the design and the
// task it runs the gate's re-deriving checker (synth/certify.h check_design_certificate): the same check that
// `mcverify run` requires. Without them only the certificate's internal consistency can be checked
// (verify/certificate.h), and the output says so. Either way it reports who signed it (verify/signature.h).

#include <cstdint>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/command.h"
#include "core/error.h"
#include "core/io.h"
#include "exec/task_spec.h"
#include "synth/certify.h"
#include "verify/certificate.h"
#include "verify/signature.h"

namespace {

using namespace mcv;

struct CheckArgs {
  std::string certificate, design, task, trusted_key;
  int threads = 0;
  std::uint64_t audit_seed = 0;
  bool json = false;
};

void print(const CheckArgs& a, const verify::CertificateCheck& report, const std::string& scope,
           const std::string& signer, Json extra) {
  if (a.json) {
    Json j = report.to_json();
    j["scope"] = scope;
    for (const auto& [k, v] : extra.items()) j[k] = v;
    cli::emit_json(j, "");
    return;
  }
  if (report.ok())
    std::cout << a.certificate << ": certificate checks, " << scope << " (" << report.verified.size()
              << " checks agree)\n";
  for (const std::string& m : report.mismatches) std::cout << a.certificate << ": mismatch: " << m << "\n";
  std::cout << a.certificate << ": signature: " << signer << "\n";
}

// Internal consistency only: recomputations from the stored evidence, and the signature.
int check_internal(const CheckArgs& a, const Json& cert, const std::optional<std::string>& trusted) {
  const verify::SignatureCheck signature = verify::check_signature(cert, trusted);
  verify::CertificateCheck report = verify::check_certificate(cert, a.certificate);
  if (!signature.ok()) report.mismatches.push_back("signature: " + signature.message);
  print(a, report,
        "internal consistency only (without --design and --task nothing was re-derived from the design; mcverify "
        "run never accepts this)",
        signature.message, Json{{"signature", verify::signature_report(signature)}});
  return report.ok() ? 0 : static_cast<int>(ExitCode::kRefuted);
}

int check_against_design(const CheckArgs& a, const Json& cert, const std::optional<std::string>& trusted) {
  const exec::TaskSpec task = exec::load_task_spec(a.task);
  synth::GateOptions g;
  g.trusted_key = trusted;
  g.audit.seed = a.audit_seed;
  g.audit.threads = a.threads;
  const synth::GateReport r = synth::check_design_certificate(cert, a.certificate, read_text_file(a.design), task,
                                                              read_text_file(a.task), g);
  print(a, r.check, "re-derived from the design and the task", r.signer,
        Json{{"audit_seed", r.audit_seed}, {"signer", r.signer}});
  return r.ok() ? 0 : static_cast<int>(ExitCode::kRefuted);
}

cli::RunFn setup_check(CLI::App& sub) {
  auto a = std::make_shared<CheckArgs>();
  sub.add_option("CERT", a->certificate, "certificate JSON file")->required();
  sub.add_option("--design", a->design, "design text file (with --task: re-derive the certificate from it)");
  sub.add_option("--task", a->task, "task file (with --design)");
  sub.add_option("--trusted-key", a->trusted_key,
                 "Ed25519 public key file (mcverify keygen): the certificate must carry a valid signature by it");
  sub.add_option("--threads", a->threads, "worker threads of the audit (0: all cores)");
  sub.add_option("--audit-seed", a->audit_seed, "seed choosing the re-simulated samples (0: drawn at check time)");
  sub.add_flag("--json", a->json, "print the check report as JSON");
  sub.footer(std::string("With --design and --task: the gate's checker. It compiles the design, re-derives every "
                         "deterministic obligation and compares it with the stored evidence, requires every "
                         "obligation the design's templates and the task bring to be certified, enforces the task's "
                         "sample counts, confidence and the certificate seeds, and re-simulates a subset of each "
                         "sampled claim's samples of its own choosing. Without them: internal consistency only "
                         "(residuals, eigenvalues and sample bounds recomputed from the stored values). An invalid "
                         "signature fails the check; with --trusted-key so do an unsigned certificate and a "
                         "signature by another key. A signature says who produced the certificate, not that it is "
                         "correct.\n") +
             cli::kExitCodesHelp);
  return [a]() -> int {
    if (a->design.empty() != a->task.empty()) throw InputError("--design and --task go together");
    if (a->threads < 0) throw InputError("--threads: expected a non-negative number");
    const Json cert = read_json_file(a->certificate);
    const std::optional<std::string> trusted =
        a->trusted_key.empty() ? std::nullopt : std::optional<std::string>(a->trusted_key);
    return a->design.empty() ? check_internal(*a, cert, trusted) : check_against_design(*a, cert, trusted);
  };
}

}  // namespace

MCV_REGISTER_COMMAND("check", "re-verify a certificate: re-derived from --design and --task, or internal only",
                     setup_check);
