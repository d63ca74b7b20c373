// mcverify check CERT [--design D --task T]: re-verifies a certificate independently (verify/certificate.h).

#include <iostream>
#include <memory>
#include <optional>

#include "cli/command.h"
#include "core/error.h"
#include "core/io.h"
#include "verify/certificate.h"

namespace {

struct CheckArgs {
  std::string certificate, design, task;
  bool json = false;
};

mcv::cli::RunFn setup_check(CLI::App& sub) {
  auto a = std::make_shared<CheckArgs>();
  sub.add_option("CERT", a->certificate, "certificate JSON file")->required();
  sub.add_option("--design", a->design, "design text file: its canonical SHA-256 must match design_sha256");
  sub.add_option("--task", a->task, "task file: its canonical SHA-256 must match task_sha256");
  sub.add_flag("--json", a->json, "print the check report as JSON");
  sub.footer(std::string("Recomputes the hashes (when --design/--task are given), Riccati residuals, gains and "
                         "closed-loop eigenvalues from the stored matrices, and the sample bounds; fails naming the "
                         "first altered value.\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    const mcv::Json cert = mcv::read_json_file(a->certificate);
    std::optional<std::string> design, task;
    if (!a->design.empty()) design = mcv::read_text_file(a->design);
    if (!a->task.empty()) task = mcv::read_text_file(a->task);
    const mcv::verify::CertificateCheck report = mcv::verify::check_certificate(cert, a->certificate, design, task);
    if (a->json) {
      mcv::cli::emit_json(report.to_json(), "");
    } else if (report.ok()) {
      std::cout << a->certificate << ": certificate checks (" << report.verified.size() << " values recomputed)\n";
    } else {
      for (const std::string& m : report.mismatches) std::cout << a->certificate << ": mismatch: " << m << "\n";
    }
    return report.ok() ? static_cast<int>(mcv::ExitCode::kSuccess) : static_cast<int>(mcv::ExitCode::kRefuted);
  };
}

}  // namespace

MCV_REGISTER_COMMAND("check", "re-verify a certificate: hashes, Riccati residuals, eigenvalues, sample bounds",
                     setup_check);
