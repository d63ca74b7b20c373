// mcverify check CERT [--design D --task T] [--trusted-key K]: re-verifies a certificate independently
// (verify/certificate.h) and reports who signed it (verify/signature.h).

#include <iostream>
#include <memory>
#include <optional>

#include "cli/command.h"
#include "core/error.h"
#include "core/io.h"
#include "verify/certificate.h"
#include "verify/signature.h"

namespace {

struct CheckArgs {
  std::string certificate, design, task, trusted_key;
  bool json = false;
};

mcv::cli::RunFn setup_check(CLI::App& sub) {
  auto a = std::make_shared<CheckArgs>();
  sub.add_option("CERT", a->certificate, "certificate JSON file")->required();
  sub.add_option("--design", a->design, "design text file: its canonical SHA-256 must match design_sha256");
  sub.add_option("--task", a->task, "task file: its canonical SHA-256 must match task_sha256");
  sub.add_option("--trusted-key", a->trusted_key,
                 "Ed25519 public key file (mcverify keygen): the certificate must carry a valid signature by it");
  sub.add_flag("--json", a->json, "print the check report as JSON (\"signature\": who signed; \"ok\": both)");
  sub.footer(std::string("Recomputes the hashes (when --design/--task are given), Riccati residuals, gains and "
                         "closed-loop eigenvalues from the stored matrices, and the sample bounds; fails naming the "
                         "first altered value. Then reports the signature (key id; valid, invalid or unsigned): an "
                         "invalid signature fails the check, and with --trusted-key so do an unsigned certificate "
                         "and a signature by any other key. A signature says who produced the certificate, not "
                         "that it is correct.\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    const mcv::Json cert = mcv::read_json_file(a->certificate);
    // First, so that a bad key file is exit 2 before anything is reported.
    const mcv::verify::SignatureCheck signature = mcv::verify::check_signature(
        cert, a->trusted_key.empty() ? std::nullopt : std::optional<std::string>(a->trusted_key));
    std::optional<std::string> design, task;
    if (!a->design.empty()) design = mcv::read_text_file(a->design);
    if (!a->task.empty()) task = mcv::read_text_file(a->task);
    const mcv::verify::CertificateCheck report = mcv::verify::check_certificate(cert, a->certificate, design, task);
    const bool ok = report.ok() && signature.ok();
    if (a->json) {
      mcv::Json j = report.to_json();
      j["signature"] = mcv::verify::signature_report(signature);
      j["ok"] = ok;
      mcv::cli::emit_json(j, "");
    } else {
      if (report.ok())
        std::cout << a->certificate << ": certificate checks (" << report.verified.size() << " values recomputed)\n";
      for (const std::string& m : report.mismatches) std::cout << a->certificate << ": mismatch: " << m << "\n";
      std::cout << a->certificate << ": signature: " << signature.message << "\n";
    }
    return ok ? static_cast<int>(mcv::ExitCode::kSuccess) : static_cast<int>(mcv::ExitCode::kRefuted);
  };
}

}  // namespace

MCV_REGISTER_COMMAND("check", "re-verify a certificate: hashes, Riccati residuals, eigenvalues, sample bounds",
                     setup_check);
