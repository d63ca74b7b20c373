#include "verify/signature.h"

#include <fcntl.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "core/error.h"
#include "core/hash.h"

namespace mcv::verify {

namespace {

constexpr std::size_t kPublicKeyBytes = 32;
constexpr std::size_t kSignatureBytes = 64;
constexpr const char* kAlgorithm = "ed25519";
constexpr const char* kFields[] = {"algorithm", "public_key", "key_id", "value"};

// unique_ptr deleters calling the OpenSSL free function of each type.
template <auto Free>
struct Deleter {
  template <class T>
  void operator()(T* p) const {
    Free(p);
  }
};
using Pkey = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY_free>>;
using PkeyCtx = std::unique_ptr<EVP_PKEY_CTX, Deleter<EVP_PKEY_CTX_free>>;
using MdCtx = std::unique_ptr<EVP_MD_CTX, Deleter<EVP_MD_CTX_free>>;
using Bio = std::unique_ptr<BIO, Deleter<BIO_free_all>>;

const unsigned char* bytes(const std::string& s) { return reinterpret_cast<const unsigned char*>(s.data()); }
unsigned char* bytes(std::string& s) { return reinterpret_cast<unsigned char*>(s.data()); }

// Drains OpenSSL's thread-local error queue into one line, so that every failure is reported in words and stale
// entries never leak into a later message.
std::string openssl_errors() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? "no detail from OpenSSL" : out;
}

// An OpenSSL call that cannot fail on valid input failed (allocation, library state): an internal error.
[[noreturn]] void openssl_failure(const std::string& what) {
  throw std::runtime_error("OpenSSL: " + what + " failed: " + openssl_errors());
}

// A user-supplied string in a message: JSON-quoted (control bytes escaped) and cut to a readable length.
std::string quoted(const std::string& s) {
  constexpr std::size_t kMax = 40;
  const std::string cut = s.size() > kMax ? s.substr(0, kMax) + "..." : s;
  return Json(cut).dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::string base64_encode(const std::string& raw) {
  std::string out(4 * ((raw.size() + 2) / 3) + 1, '\0');  // EVP_EncodeBlock writes a terminating NUL
  const int n = EVP_EncodeBlock(bytes(out), bytes(raw), static_cast<int>(raw.size()));
  out.resize(static_cast<std::size_t>(n));
  return out;
}

// The bytes of `text` when it is canonical padded base64 of exactly `size` bytes. EVP_DecodeBlock alone is too
// lenient: it skips surrounding whitespace and returns the padding as extra zero bytes, so the length is fixed
// here and the result is re-encoded and compared (which also rejects non-zero unused bits).
std::optional<std::string> base64_decode_exact(const std::string& text, std::size_t size) {
  if (text.size() != 4 * ((size + 2) / 3)) return std::nullopt;
  std::string out(text.size() / 4 * 3, '\0');
  if (EVP_DecodeBlock(bytes(out), bytes(text), static_cast<int>(text.size())) < 0) {
    ERR_clear_error();
    return std::nullopt;
  }
  out.resize(size);
  if (base64_encode(out) != text) return std::nullopt;
  return out;
}

// Refuses the passphrase prompt OpenSSL would otherwise show for an encrypted key: it would hang a batch run.
int no_passphrase(char*, int, int, void*) { return -1; }

// An Ed25519 key from a PEM file (private or public); InputError naming the file for anything else.
Pkey read_pem_key(const std::string& path, bool private_key) {
  const std::string text = read_text_file(path);
  Bio bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  if (!bio) openssl_failure("BIO_new_mem_buf");
  Pkey key(private_key ? PEM_read_bio_PrivateKey(bio.get(), nullptr, no_passphrase, nullptr)
                       : PEM_read_bio_PUBKEY(bio.get(), nullptr, no_passphrase, nullptr));
  if (!key)
    throw InputError(path + ": not " +
                     (private_key ? "an unencrypted PEM private key (BEGIN PRIVATE KEY)"
                                  : "a PEM public key (BEGIN PUBLIC KEY)") +
                     ": " + openssl_errors());
  if (!EVP_PKEY_is_a(key.get(), "ED25519")) {
    const char* type = EVP_PKEY_get0_type_name(key.get());
    throw InputError(path + ": the key is " + (type ? type : "of another type") + ", expected Ed25519");
  }
  return key;
}

std::string raw_public_key_of(const EVP_PKEY* key) {
  std::string raw(kPublicKeyBytes, '\0');
  std::size_t len = raw.size();
  if (EVP_PKEY_get_raw_public_key(key, bytes(raw), &len) != 1 || len != kPublicKeyBytes)
    openssl_failure("EVP_PKEY_get_raw_public_key");
  return raw;
}

Pkey generate_ed25519() {
  PkeyCtx ctx(EVP_PKEY_CTX_new_id(EVP_PKEY_ED25519, nullptr));
  EVP_PKEY* key = nullptr;
  if (!ctx || EVP_PKEY_keygen_init(ctx.get()) != 1 || EVP_PKEY_keygen(ctx.get(), &key) != 1)
    openssl_failure("Ed25519 key generation");
  return Pkey(key);
}

// PKCS#8 (private) or SubjectPublicKeyInfo (public) PEM text of `key`.
std::string pem_of(EVP_PKEY* key, bool private_key) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio) openssl_failure("BIO_new");
  const int ok = private_key ? PEM_write_bio_PKCS8PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr)
                             : PEM_write_bio_PUBKEY(bio.get(), key);
  if (ok != 1) openssl_failure(private_key ? "PEM_write_bio_PKCS8PrivateKey" : "PEM_write_bio_PUBKEY");
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

bool write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

// A file written in full under a temporary name in its target's folder and moved into place by commit(); the
// temporary is removed when it is never committed. mkstemp creates it with mode 0600, so a private key is never
// readable by others, not even before the chmod.
class StagedFile {
 public:
  StagedFile(std::string path, const std::string& text, mode_t mode) : path_(std::move(path)) {
    const std::filesystem::path target(path_);
    std::string name = (target.parent_path() / ("." + target.filename().string() + ".XXXXXX")).string();
    const int fd = ::mkstemp(name.data());
    if (fd < 0) throw InputError(path_ + ": cannot create a file in its folder (" + std::strerror(errno) + ")");
    tmp_ = name;
    bool ok = ::fchmod(fd, mode) == 0 && write_all(fd, text) && ::fsync(fd) == 0;
    const int err = errno;
    ok = (::close(fd) == 0) && ok;
    if (!ok) {
      ::unlink(tmp_.c_str());  // a throwing constructor runs no destructor
      throw InputError(path_ + ": write failed (" + std::strerror(err) + ")");
    }
  }
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile() {
    if (!tmp_.empty()) ::unlink(tmp_.c_str());
  }

  // RENAME_NOREPLACE makes "do not overwrite" atomic; filesystems without it (EINVAL) fall back to a check and a
  // plain rename.
  void commit(bool overwrite) {
    int err = 0;
    if (::renameat2(AT_FDCWD, tmp_.c_str(), AT_FDCWD, path_.c_str(), overwrite ? 0 : RENAME_NOREPLACE) != 0)
      err = errno;
    if (err == EINVAL && !overwrite) {
      if (std::filesystem::exists(std::filesystem::symlink_status(path_))) err = EEXIST;
      else err = std::rename(tmp_.c_str(), path_.c_str()) == 0 ? 0 : errno;
    }
    if (err == EEXIST) throw InputError(path_ + ": already exists; refusing to overwrite it");
    if (err != 0) throw InputError(path_ + ": cannot move the written file into place (" + std::strerror(err) + ")");
    tmp_.clear();
  }

 private:
  std::string path_, tmp_;
};

std::string signed_content(const Json& certificate) {
  Json content = certificate;
  content.erase("signature");
  return canonical_json(content);
}

bool ed25519_verifies(const std::string& raw_public_key, const std::string& message, const std::string& signature) {
  Pkey key(EVP_PKEY_new_raw_public_key(EVP_PKEY_ED25519, nullptr, bytes(raw_public_key), raw_public_key.size()));
  if (!key) {  // bytes that are no Ed25519 key cannot have signed anything
    ERR_clear_error();
    return false;
  }
  MdCtx ctx(EVP_MD_CTX_new());
  if (!ctx || EVP_DigestVerifyInit(ctx.get(), nullptr, nullptr, nullptr, key.get()) != 1)
    openssl_failure("EVP_DigestVerifyInit");
  const int rc = EVP_DigestVerify(ctx.get(), bytes(signature), signature.size(), bytes(message), message.size());
  ERR_clear_error();  // a failed verification queues an error; here it is an outcome, not a failure
  return rc == 1;
}

// A malformed "signature" member; the message names the field.
class Malformed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The decoded member. Filled field by field, so that the embedded key is known even when a later field is bad.
struct SignatureMember {
  std::string public_key;  // raw, 32 bytes
  std::string value;       // raw, 64 bytes
};

std::string string_member(const Json& sig, const char* name) {
  const auto it = sig.find(name);
  if (it == sig.end()) throw Malformed(std::string("signature: missing field \"") + name + "\"");
  if (!it->is_string())
    throw Malformed(std::string("signature.") + name + ": expected a string, found " + it->type_name());
  return it->get<std::string>();
}

void parse_member(const Json& sig, SignatureMember& m) {
  if (!sig.is_object()) throw Malformed(std::string("signature: expected an object, found ") + sig.type_name());
  for (auto it = sig.begin(); it != sig.end(); ++it)
    if (std::find(std::begin(kFields), std::end(kFields), it.key()) == std::end(kFields))
      throw Malformed("signature: unknown field " + quoted(it.key()) +
                      " (expected algorithm, public_key, key_id, value)");
  const std::string algorithm = string_member(sig, "algorithm");
  if (algorithm != kAlgorithm)
    throw Malformed("signature.algorithm: expected \"ed25519\", found " + quoted(algorithm));
  const auto key = base64_decode_exact(string_member(sig, "public_key"), kPublicKeyBytes);
  if (!key) throw Malformed("signature.public_key: expected base64 of a 32-byte Ed25519 public key");
  m.public_key = *key;
  const std::string claimed_id = string_member(sig, "key_id");
  if (claimed_id != key_id_of(m.public_key))
    throw Malformed("signature.key_id: " + quoted(claimed_id) + " is not the id of the embedded public key (" +
                    key_id_of(m.public_key) + ")");
  const auto value = base64_decode_exact(string_member(sig, "value"), kSignatureBytes);
  if (!value) throw Malformed("signature.value: expected base64 of a 64-byte Ed25519 signature");
  m.value = *value;
}

}  // namespace

std::string key_id_of(const std::string& raw_public_key) { return sha256_hex(raw_public_key).substr(0, 16); }

std::string generate_keypair(const std::string& private_pem_path, const std::string& public_pem_path,
                             bool overwrite) {
  require(!private_pem_path.empty() && !public_pem_path.empty(), "key files: a path is empty");
  namespace fs = std::filesystem;
  require(fs::absolute(private_pem_path).lexically_normal() != fs::absolute(public_pem_path).lexically_normal(),
          private_pem_path + ": the private and the public key need two different files");
  // Checked before anything is written, so that a refusal leaves both files as they were.
  if (!overwrite)
    for (const std::string& path : {private_pem_path, public_pem_path})
      if (fs::exists(fs::symlink_status(path))) throw InputError(path + ": already exists; refusing to overwrite it");

  const Pkey key = generate_ed25519();
  StagedFile private_file(private_pem_path, pem_of(key.get(), true), 0600);
  StagedFile public_file(public_pem_path, pem_of(key.get(), false), 0644);
  private_file.commit(overwrite);
  try {
    public_file.commit(overwrite);
  } catch (const InputError&) {
    ::unlink(private_pem_path.c_str());  // never leave a private key without its public half
    throw;
  }
  return key_id_of(raw_public_key_of(key.get()));
}

struct SigningKey::Impl {
  Pkey key;
  std::string path, raw_public_key, key_id;
};

SigningKey SigningKey::load(const std::string& private_pem_path) {
  auto impl = std::make_shared<Impl>();
  impl->key = read_pem_key(private_pem_path, true);
  impl->path = private_pem_path;
  impl->raw_public_key = raw_public_key_of(impl->key.get());
  impl->key_id = key_id_of(impl->raw_public_key);
  return SigningKey(std::move(impl));
}

const std::string& SigningKey::path() const { return impl_->path; }
const std::string& SigningKey::raw_public_key() const { return impl_->raw_public_key; }
const std::string& SigningKey::key_id() const { return impl_->key_id; }

std::string SigningKey::sign(const std::string& message) const {
  MdCtx ctx(EVP_MD_CTX_new());
  std::string signature(kSignatureBytes, '\0');
  std::size_t len = signature.size();
  // Ed25519 hashes internally: no digest (EVP_sha256() fails) and one-shot EVP_DigestSign only (PITFALLS.md).
  if (!ctx || EVP_DigestSignInit(ctx.get(), nullptr, nullptr, nullptr, impl_->key.get()) != 1 ||
      EVP_DigestSign(ctx.get(), bytes(signature), &len, bytes(message), message.size()) != 1 || len != kSignatureBytes)
    openssl_failure("Ed25519 signing with " + impl_->path);
  return signature;
}

void sign_certificate(Json& certificate, const SigningKey& key) {
  if (!certificate.is_object())
    throw InputError(std::string("sign_certificate: expected a certificate JSON object, found ") +
                     certificate.type_name());
  const std::string signature = key.sign(signed_content(certificate));
  certificate["signature"] = Json{{"algorithm", kAlgorithm},
                                  {"public_key", base64_encode(key.raw_public_key())},
                                  {"key_id", key.key_id()},
                                  {"value", base64_encode(signature)}};
}

void sign_certificate(Json& certificate, const std::string& private_pem_path) {
  sign_certificate(certificate, SigningKey::load(private_pem_path));
}

const char* to_string(SignatureStatus s) {
  switch (s) {
    case SignatureStatus::kUnsigned: return "unsigned";
    case SignatureStatus::kValid: return "valid";
    case SignatureStatus::kInvalid: return "invalid";
    case SignatureStatus::kUntrusted: return "untrusted";
  }
  return "invalid";
}

bool SignatureCheck::ok() const {
  return status == SignatureStatus::kValid || (status == SignatureStatus::kUnsigned && trusted_key_id.empty());
}

SignatureCheck check_signature(const Json& certificate, const std::optional<std::string>& trusted_public_pem_path) {
  SignatureCheck out;
  std::string trusted_key;
  if (trusted_public_pem_path) {
    trusted_key = raw_public_key_of(read_pem_key(*trusted_public_pem_path, false).get());
    out.trusted_key_id = key_id_of(trusted_key);
  }
  if (!certificate.is_object() || !certificate.contains("signature")) {
    out.status = SignatureStatus::kUnsigned;
    out.message = trusted_key.empty() ? "unsigned"
                                      : "unsigned, but a signature by the trusted key " + out.trusted_key_id +
                                            " is required";
    return out;
  }
  SignatureMember m;
  try {
    parse_member(certificate["signature"], m);
  } catch (const Malformed& e) {
    out.status = SignatureStatus::kInvalid;
    if (!m.public_key.empty()) out.key_id = key_id_of(m.public_key);
    out.message = std::string("invalid: ") + e.what();
    return out;
  }
  out.key_id = key_id_of(m.public_key);
  if (!ed25519_verifies(m.public_key, signed_content(certificate), m.value)) {
    out.status = SignatureStatus::kInvalid;
    out.message = "invalid: signature.value does not verify against the embedded key " + out.key_id +
                  ": the certificate was changed after it was signed";
  } else if (!trusted_key.empty() && m.public_key != trusted_key) {
    out.status = SignatureStatus::kUntrusted;
    out.message = "untrusted: the signature by key " + out.key_id + " verifies, but the trusted key is " +
                  out.trusted_key_id;
  } else {
    out.status = SignatureStatus::kValid;
    out.message = "valid Ed25519 signature by key " + out.key_id +
                  (trusted_key.empty() ? " (no trusted key given: this says which key signed, not whether to trust it)"
                                       : ", the trusted key");
  }
  return out;
}

Json signature_report(const SignatureCheck& check) {
  auto id_or_null = [](const std::string& id) { return id.empty() ? Json(nullptr) : Json(id); };
  return Json{{"status", to_string(check.status)},
              {"ok", check.ok()},
              {"key_id", id_or_null(check.key_id)},
              {"trusted_key_id", id_or_null(check.trusted_key_id)},
              {"message", check.message}};
}

}  // namespace mcv::verify
