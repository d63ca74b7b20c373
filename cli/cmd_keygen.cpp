// mcverify keygen --private FILE --public FILE [--force] [--json]: a new Ed25519 key pair for signing
// certificates (verify/signature.h).

#include <iostream>
#include <memory>

#include "cli/command.h"
#include "verify/signature.h"

namespace {

struct KeygenArgs {
  std::string private_path, public_path;
  bool force = false, json = false;
};

mcv::cli::RunFn setup_keygen(CLI::App& sub) {
  auto a = std::make_shared<KeygenArgs>();
  sub.add_option("--private", a->private_path, "private key file to write (PEM PKCS#8, mode 0600)")->required();
  sub.add_option("--public", a->public_path, "public key file to write (PEM SubjectPublicKeyInfo)")->required();
  sub.add_flag("--force", a->force, "replace existing key files (default: refuse, exit 2)");
  sub.add_flag("--json", a->json, "print {\"key_id\", \"private\", \"public\"} as JSON");
  sub.footer(std::string("Writes a new Ed25519 key pair, each file in full under a temporary name and then renamed "
                         "into place. Sign certificates with `verify --sign-key` or `synthesize --sign-key` (the "
                         "private key); check who signed with `check --trusted-key` (the public key). The key id is "
                         "the first 16 hex digits of SHA-256 of the raw public key. Exit 0 when written, 2 when a "
                         "file exists (without --force) or cannot be written.\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    const std::string key_id = mcv::verify::generate_keypair(a->private_path, a->public_path, a->force);
    if (a->json) {
      mcv::cli::emit_json(mcv::Json{{"key_id", key_id}, {"private", a->private_path}, {"public", a->public_path}}, "");
    } else {
      std::cout << "key " << key_id << ": private key -> " << a->private_path << " (mode 0600, keep it secret), "
                << "public key -> " << a->public_path << "\n";
    }
    return 0;
  };
}

}  // namespace

MCV_REGISTER_COMMAND("keygen", "write a new Ed25519 key pair for signing certificates", setup_keygen);
