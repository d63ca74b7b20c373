#pragma once
// Ed25519 signatures on certificates (OpenSSL 3).
//
// What a signature covers: canonical_json (core/io.h) of the whole certificate JSON without its "signature"
// member: every field, volatile ones ("created", timings) included, so one changed value anywhere makes the
// signature invalid. Whitespace and key order of the file do not matter (the canonical text sorts keys).
// What it means: the holder of the private key produced (or endorsed) exactly this certificate. It does not mean
// the certificate is correct: check_certificate and the gate still re-derive the evidence from the design.
//
// The member added by sign_certificate (every field required, no others allowed):
//   "signature": {"algorithm": "ed25519",
//                 "public_key": base64 of the raw 32-byte public key,
//                 "key_id": first 16 hex digits of SHA-256 of the raw public key,
//                 "value": base64 of the 64-byte signature}
// Key files: PEM PKCS#8 private keys ("BEGIN PRIVATE KEY", unencrypted) and SubjectPublicKeyInfo PEM public keys
// ("BEGIN PUBLIC KEY"), as generate_keypair and `openssl genpkey -algorithm ed25519` write them.
//
// Errors: a bad key file (missing, unreadable, not PEM, not Ed25519, encrypted) throws mcv::InputError naming the
// file. A bad signature member inside a certificate never throws: it is SignatureStatus::kInvalid with a message
// naming the field.
//
// Use at a gate (`check --trusted-key`, `run --trusted-key`):
//   const SignatureCheck s = check_signature(certificate_json, trusted_key_path);  // std::nullopt: any signer
//   if (!s.ok()) refuse(s.message);

#include <memory>
#include <optional>
#include <string>

#include "core/io.h"

namespace mcv::verify {

// key_id of a raw Ed25519 public key: the first 16 hex digits of its SHA-256.
std::string key_id_of(const std::string& raw_public_key);

// Writes a new Ed25519 key pair: the private key with mode 0600, the public key with mode 0644. Both files are
// written in full under temporary names and then renamed into place, so an interrupted run leaves neither
// half-written. Unless `overwrite`, an existing file at either path is an InputError and nothing is written; an
// unwritable folder or equal paths are InputErrors too. Returns the key_id.
std::string generate_keypair(const std::string& private_pem_path, const std::string& public_pem_path,
                             bool overwrite = false);

// A loaded private key. Load it before long work so that a bad key file fails fast, then sign with it at the end
// (the file is not read again). Copies share the key.
class SigningKey {
 public:
  // Throws InputError naming the file when it is not an unencrypted PEM Ed25519 private key.
  static SigningKey load(const std::string& private_pem_path);
  const std::string& path() const;
  const std::string& raw_public_key() const;  // 32 bytes
  const std::string& key_id() const;           // key_id_of(raw_public_key())
  std::string sign(const std::string& message) const;  // the raw 64-byte Ed25519 signature of `message`

  struct Impl;  // the OpenSSL key (signature.cpp)

 private:
  explicit SigningKey(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

// Adds (or replaces) certificate["signature"]: signs canonical_json of the certificate without "signature".
// Throws InputError when `certificate` is not a JSON object. Ed25519 is deterministic: equal content and key give
// an equal signature.
void sign_certificate(Json& certificate, const SigningKey& key);
void sign_certificate(Json& certificate, const std::string& private_pem_path);  // SigningKey::load, then sign

enum class SignatureStatus {
  kUnsigned,   // no "signature" member
  kValid,      // verifies against the embedded key, and that key is the trusted key when one is given
  kInvalid,    // malformed member, unknown algorithm, or does not verify (content altered after signing)
  kUntrusted,  // verifies, but by a key other than the trusted one (only when a trusted key is given)
};
const char* to_string(SignatureStatus s);  // "unsigned", "valid", "invalid", "untrusted"

struct SignatureCheck {
  SignatureStatus status = SignatureStatus::kUnsigned;
  std::string key_id;          // of the embedded public key; empty when unsigned or the key is malformed
  std::string trusted_key_id;  // of the trusted key; empty when none was given
  // In words, starting with the status: "unsigned", "valid Ed25519 signature by key 1a2b..., the trusted key",
  // "untrusted: ...", "invalid: signature.value ..." (an invalid message names the field).
  std::string message;
  // The acceptance rule of `mcverify check` and of the gate: valid passes; invalid and untrusted never pass;
  // unsigned passes only when no trusted key was given. (Anyone can delete a signature member, so only a trusted
  // key makes a signature mandatory.)
  bool ok() const;
};

// Checks certificate["signature"] (`certificate` is any JSON value; a non-object is unsigned). With a trusted key
// (a PEM public key file), valid additionally requires the embedded key to be that key. The trusted key file is
// read even when the certificate is unsigned, so that a bad file always throws InputError naming it.
SignatureCheck check_signature(const Json& certificate, const std::optional<std::string>& trusted_public_pem_path);

// {"status", "ok", "key_id" (null when empty), "trusted_key_id" (null when none), "message"}: for JSON reports.
Json signature_report(const SignatureCheck& check);

}  // namespace mcv::verify
