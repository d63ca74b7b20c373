// Ed25519 certificate signatures (verify/signature.h): key files, signing, and every way a signature can fail.

#include "verify/signature.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <functional>
#include <string>

#include "core/error.h"
#include "core/hash.h"
#include "core/io.h"
#include "verify/certificate.h"
#include "verify/riccati.h"

namespace mcv::verify {
namespace {

namespace fs = std::filesystem;

// RFC 8032 section 7.1, test 1: the secret key as PKCS#8 PEM, its public key, and the signature of the empty
// message.
const char* kRfc8032Private =
    "-----BEGIN PRIVATE KEY-----\n"
    "MC4CAQAwBQYDK2VwBCIEIJ1hsZ3v/VpguoRK9JLsLMREScVpezJpGXA7rAMcrn9g\n"
    "-----END PRIVATE KEY-----\n";
const char* kRfc8032Public =
    "-----BEGIN PUBLIC KEY-----\n"
    "MCowBQYDK2VwAyEA11qYAYKxCrfVS/7TyWQHOg7hcvPapiMlrwIaaPcHURo=\n"
    "-----END PUBLIC KEY-----\n";
const char* kRfc8032PublicHex = "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a";
const char* kRfc8032EmptySignatureHex =
    "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e065224901555fb8821590a33bacc61e39701cf9b46bd25bf5f0595bbe2465"
    "5141438e7a100b";

// Keys of other algorithms and an encrypted Ed25519 key (passphrase "secret"), from `openssl genpkey`.
const char* kP256Private =
    "-----BEGIN PRIVATE KEY-----\n"
    "MIGHAgEAMBMGByqGSM49AgEGCCqGSM49AwEHBG0wawIBAQQg87aeYZ20PQPEECO/\n"
    "QMK/SyKneyjIzIPKM4WujQzzJQihRANCAATGkrY36nbJzy1D20agU985Kq3GTca+\n"
    "vF8uHjEnzCB2LxrIcWZb98Lqc9xrouMN1anw6hTLBVtfrw5sPkcB9fom\n"
    "-----END PRIVATE KEY-----\n";
const char* kX25519Public =
    "-----BEGIN PUBLIC KEY-----\n"
    "MCowBQYDK2VuAyEAeSSY1SqTQ1f32IuKe3104Mu8GuaVj/iFDKy3PL54dCk=\n"
    "-----END PUBLIC KEY-----\n";
const char* kEncryptedEd25519Private =
    "-----BEGIN ENCRYPTED PRIVATE KEY-----\n"
    "MIGbMFcGCSqGSIb3DQEFDTBKMCkGCSqGSIb3DQEFDDAcBAh3ZG5wAnjqvwICCAAw\n"
    "DAYIKoZIhvcNAgkFADAdBglghkgBZQMEASoEEHIpVn6mJlQIg6nOqSA5DYkEQP6q\n"
    "O7FfSMNAkpLn1MmdPtTphCTavEmAS6o8OKLI9j6TH04qo/3ev7B+Y5fsXJBiUkpA\n"
    "zSBaY655FOdU4i+6PaQ=\n"
    "-----END ENCRYPTED PRIVATE KEY-----\n";

std::string hex(const std::string& raw) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned char c : raw) {
    out += digits[c >> 4];
    out += digits[c & 0xF];
  }
  return out;
}

// A scratch folder per test, removed afterwards.
class SignatureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("mcv_signature_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    write_file_atomic(path(name), text);
    return path(name);
  }
  // A key pair "<name>.pem" / "<name>.pub.pem"; returns the private key path.
  std::string keypair(const std::string& name) const {
    generate_keypair(path(name + ".pem"), path(name + ".pub.pem"));
    return path(name + ".pem");
  }

  fs::path dir_;
};

Json sample_certificate() {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R(1, 1);
  A << 0, 1, 9.81, -0.1;
  B << 0, 1;
  R << 0.1;
  const RiccatiResult res = solve_care(A, B, Q, R);
  std::vector<Obligation> obs;
  obs.push_back(check_riccati(RiccatiKind::kContinuous, A, B, Q, R, Eigen::MatrixXd(), res));
  return make_certificate("design text\n", "task text\n", "builtin", std::move(obs), Json{{"task", "balance"}})
      .to_json();
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

void expect_input_error_naming(const std::function<void()>& f, const std::string& name, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "expected InputError naming " << name;
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), name)) << e.what();
    EXPECT_TRUE(contains(e.what(), what)) << e.what();
  }
}

TEST_F(SignatureTest, MatchesTheRfc8032TestVector) {
  const SigningKey key = SigningKey::load(write("rfc.pem", kRfc8032Private));
  EXPECT_EQ(hex(key.raw_public_key()), kRfc8032PublicHex);
  EXPECT_EQ(key.key_id(), sha256_hex(key.raw_public_key()).substr(0, 16));
  EXPECT_EQ(hex(key.sign("")), kRfc8032EmptySignatureHex);
}

TEST_F(SignatureTest, KeygenSignAndVerify) {
  const std::string id = generate_keypair(path("k.pem"), path("k.pub.pem"));
  EXPECT_EQ(id.size(), 16u);
  EXPECT_TRUE(contains(read_text_file(path("k.pem")), "-----BEGIN PRIVATE KEY-----"));
  EXPECT_TRUE(contains(read_text_file(path("k.pub.pem")), "-----BEGIN PUBLIC KEY-----"));
  EXPECT_EQ(SigningKey::load(path("k.pem")).key_id(), id);

  Json cert = sample_certificate();
  sign_certificate(cert, path("k.pem"));
  const Json& sig = cert["signature"];
  EXPECT_EQ(sig["algorithm"], "ed25519");
  EXPECT_EQ(sig["key_id"], id);
  EXPECT_EQ(sig["public_key"].get<std::string>().size(), 44u);  // base64 of 32 bytes
  EXPECT_EQ(sig["value"].get<std::string>().size(), 88u);       // base64 of 64 bytes

  const SignatureCheck any = check_signature(cert, std::nullopt);
  EXPECT_EQ(any.status, SignatureStatus::kValid) << any.message;
  EXPECT_EQ(any.key_id, id);
  EXPECT_TRUE(any.ok());
  const SignatureCheck trusted = check_signature(cert, path("k.pub.pem"));
  EXPECT_EQ(trusted.status, SignatureStatus::kValid) << trusted.message;
  EXPECT_EQ(trusted.trusted_key_id, id);
  EXPECT_TRUE(trusted.ok());
  EXPECT_TRUE(contains(trusted.message, "trusted key")) << trusted.message;

  const Json report = signature_report(trusted);
  EXPECT_EQ(report["status"], "valid");
  EXPECT_EQ(report["ok"], true);
  EXPECT_EQ(report["key_id"], id);
}

TEST_F(SignatureTest, SurvivesWritingAndReadingTheFile) {
  Json cert = sample_certificate();
  sign_certificate(cert, keypair("k"));
  write("cert.json", cert.dump(2) + "\n");
  EXPECT_EQ(check_signature(read_json_file(path("cert.json")), path("k.pub.pem")).status, SignatureStatus::kValid);
}

// Ed25519 is deterministic: the signature is a function of the key and the canonical content only.
TEST_F(SignatureTest, SignaturesAreDeterministic) {
  const std::string key = keypair("k");
  const Json cert = sample_certificate();
  Json a = cert, b = cert;
  sign_certificate(a, key);
  sign_certificate(b, key);
  EXPECT_EQ(a["signature"], b["signature"]);
  sign_certificate(a, key);  // re-signing replaces the member; the old one is not part of the content
  EXPECT_EQ(a["signature"], b["signature"]);
  Json c = Json::parse(cert.dump(4));  // same value, other text
  sign_certificate(c, key);
  EXPECT_EQ(c["signature"]["value"], a["signature"]["value"]);
  Json d = cert;
  d["created"] = "2000-01-01T00:00:00Z";
  sign_certificate(d, key);
  EXPECT_NE(d["signature"]["value"], a["signature"]["value"]);
}

// A digit becomes the next digit, a letter the next letter of its case; anything else becomes a space.
char changed(char c) {
  if (std::isdigit(static_cast<unsigned char>(c))) return c == '9' ? '0' : static_cast<char>(c + 1);
  if (std::islower(static_cast<unsigned char>(c))) return c == 'z' ? 'a' : static_cast<char>(c + 1);
  if (std::isupper(static_cast<unsigned char>(c))) return c == 'Z' ? 'A' : static_cast<char>(c + 1);
  return c == ' ' ? 'x' : ' ';
}

// Changes every byte of the signed file in turn: whenever the file still parses to a different value (content or
// signature member), the signature is invalid; when it parses to the same value (a whitespace change), valid.
TEST_F(SignatureTest, EveryChangedByteOfTheFileIsCaught) {
  Json cert = sample_certificate();
  sign_certificate(cert, keypair("k"));
  const std::string text = cert.dump(2);
  int altered = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    std::string t = text;
    t[i] = changed(t[i]);
    Json j;
    try {
      j = Json::parse(t);
    } catch (const Json::parse_error&) {
      continue;  // no longer JSON: the checker rejects the file before any signature
    }
    const SignatureCheck c = check_signature(j, std::nullopt);
    // A renamed "signature" key leaves an unsigned certificate: removing a signature is always possible, and only a
    // required trusted key catches it.
    const SignatureStatus expected = j == cert                   ? SignatureStatus::kValid
                                     : !j.contains("signature") ? SignatureStatus::kUnsigned
                                                                : SignatureStatus::kInvalid;
    if (j != cert) ++altered;
    EXPECT_STREQ(to_string(c.status), to_string(expected)) << "byte " << i << " ('" << text[i] << "'): " << c.message;
  }
  EXPECT_GT(altered, static_cast<int>(text.size() / 3));  // many changes still parse: values, keys, base64
}

TEST_F(SignatureTest, AnotherTrustedKeyIsUntrusted) {
  Json cert = sample_certificate();
  sign_certificate(cert, keypair("alice"));
  keypair("bob");
  const SignatureCheck c = check_signature(cert, path("bob.pub.pem"));
  EXPECT_EQ(c.status, SignatureStatus::kUntrusted) << c.message;
  EXPECT_FALSE(c.ok());
  EXPECT_EQ(c.key_id, SigningKey::load(path("alice.pem")).key_id());
  EXPECT_EQ(c.trusted_key_id, SigningKey::load(path("bob.pem")).key_id());
  EXPECT_TRUE(contains(c.message, c.key_id) && contains(c.message, c.trusted_key_id)) << c.message;
  EXPECT_EQ(signature_report(c)["status"], "untrusted");
}

TEST_F(SignatureTest, UnsignedIsUnsignedAndFailsOnlyWhenAKeyIsRequired) {
  const Json cert = sample_certificate();
  const SignatureCheck free = check_signature(cert, std::nullopt);
  EXPECT_EQ(free.status, SignatureStatus::kUnsigned);
  EXPECT_TRUE(free.ok());
  EXPECT_TRUE(free.key_id.empty());
  EXPECT_TRUE(signature_report(free)["key_id"].is_null());
  keypair("k");
  const SignatureCheck required = check_signature(cert, path("k.pub.pem"));
  EXPECT_EQ(required.status, SignatureStatus::kUnsigned);
  EXPECT_FALSE(required.ok());
  EXPECT_TRUE(contains(required.message, "required")) << required.message;
}

// Each field of the member, altered in each way, gives invalid with a message naming the field.
TEST_F(SignatureTest, TamperedSignatureFieldsAreInvalid) {
  Json cert = sample_certificate();
  sign_certificate(cert, keypair("k"));
  Json other = sample_certificate();
  sign_certificate(other, keypair("other"));
  const Json& sig = cert["signature"];
  const std::string key = sig["public_key"], value = sig["value"];
  // The last base64 digit of a 32-byte key carries 2 unused bits; setting one decodes to the same key but is not
  // canonical base64.
  std::string noncanonical_key = key;
  static const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  noncanonical_key[42] = alphabet[alphabet.find(key[42]) + 1];

  struct Case {
    std::string field;
    Json member;
  };
  auto with = [&](const std::string& field, const Json& v) {
    Json m = sig;
    m[field] = v;
    return Case{field, m};
  };
  auto without = [&](const std::string& field) {
    Json m = sig;
    m.erase(field);
    return Case{field, m};
  };
  Json other_key = sig;  // a consistent key and id of another key pair: the value does not verify under it
  other_key["public_key"] = other["signature"]["public_key"];
  other_key["key_id"] = other["signature"]["key_id"];
  Json extra = sig;
  extra["comment"] = "hello";
  const std::vector<Case> cases = {
      with("algorithm", "rsa"), with("algorithm", 25519), without("algorithm"),
      with("public_key", 1), with("public_key", "!!!!" + key.substr(4)), with("public_key", key.substr(0, 40)),
      with("public_key", key + "AAAA"), with("public_key", " " + key.substr(1)), with("public_key", noncanonical_key),
      without("public_key"),
      with("key_id", "0000000000000000"), with("key_id", Json::array()), without("key_id"),
      with("value", other["signature"]["value"]), with("value", value.substr(0, 84)),
      with("value", "*" + value.substr(1)), with("value", nullptr), without("value"),
      Case{"value", other_key},  // the message names the value: it is what fails to verify
      Case{"comment", extra},
      Case{"signature", "ed25519"}, Case{"signature", Json::array()},
  };
  for (const Case& c : cases) {
    Json t = cert;
    t["signature"] = c.member;
    const SignatureCheck r = check_signature(t, std::nullopt);
    EXPECT_EQ(r.status, SignatureStatus::kInvalid) << c.member.dump();
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.message, c.field)) << r.message;
  }
}

TEST_F(SignatureTest, PrivateKeyIs0600AndPublicKey0644) {
  keypair("k");
  struct stat st {};
  ASSERT_EQ(::stat(path("k.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  ASSERT_EQ(::stat(path("k.pub.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0644u);
  for (const auto& entry : fs::directory_iterator(dir_))  // no temporary left behind
    EXPECT_EQ(entry.path().filename().string().rfind(".", 0), std::string::npos) << entry.path();
}

TEST_F(SignatureTest, RefusesToOverwriteUnlessAsked) {
  const std::string id = generate_keypair(path("k.pem"), path("k.pub.pem"));
  const std::string before = read_text_file(path("k.pem"));
  expect_input_error_naming([&] { generate_keypair(path("k.pem"), path("new.pub.pem")); }, path("k.pem"), "exists");
  expect_input_error_naming([&] { generate_keypair(path("new.pem"), path("k.pub.pem")); }, path("k.pub.pem"),
                            "exists");
  EXPECT_EQ(read_text_file(path("k.pem")), before);
  EXPECT_FALSE(fs::exists(path("new.pem")));  // a refusal writes neither file
  EXPECT_FALSE(fs::exists(path("new.pub.pem")));
  const std::string replaced = generate_keypair(path("k.pem"), path("k.pub.pem"), /*overwrite=*/true);
  EXPECT_NE(replaced, id);
  EXPECT_EQ(SigningKey::load(path("k.pem")).key_id(), replaced);
  expect_input_error_naming([&] { generate_keypair(path("same.pem"), path("same.pem")); }, path("same.pem"),
                            "different");
  expect_input_error_naming([&] { generate_keypair(path("no/such/k.pem"), path("k2.pub.pem")); },
                            path("no/such/k.pem"), "cannot");
}

TEST_F(SignatureTest, BadKeyFilesThrowInputErrorNamingTheFile) {
  keypair("k");
  const std::string garbage = write("garbage.pem", "not a key\n");
  const std::string p256 = write("p256.pem", kP256Private);
  const std::string x25519 = write("x25519.pub.pem", kX25519Public);
  const std::string encrypted = write("encrypted.pem", kEncryptedEd25519Private);
  const Json cert = sample_certificate();

  expect_input_error_naming([&] { SigningKey::load(path("missing.pem")); }, path("missing.pem"), "cannot open");
  expect_input_error_naming([&] { SigningKey::load(garbage); }, garbage, "PEM private key");
  expect_input_error_naming([&] { SigningKey::load(path("k.pub.pem")); }, path("k.pub.pem"), "PEM private key");
  expect_input_error_naming([&] { SigningKey::load(p256); }, p256, "expected Ed25519");
  expect_input_error_naming([&] { SigningKey::load(encrypted); }, encrypted, "unencrypted");
  Json c = cert;
  expect_input_error_naming([&] { sign_certificate(c, garbage); }, garbage, "PEM private key");
  EXPECT_FALSE(c.contains("signature"));

  expect_input_error_naming([&] { check_signature(cert, path("missing.pub.pem")); }, path("missing.pub.pem"),
                            "cannot open");
  expect_input_error_naming([&] { check_signature(cert, garbage); }, garbage, "PEM public key");
  expect_input_error_naming([&] { check_signature(cert, path("k.pem")); }, path("k.pem"), "PEM public key");
  expect_input_error_naming([&] { check_signature(cert, x25519); }, x25519, "expected Ed25519");
}

TEST_F(SignatureTest, StandardPemKeysInteroperate) {
  Json cert = sample_certificate();
  sign_certificate(cert, write("rfc.pem", kRfc8032Private));
  const SignatureCheck c = check_signature(cert, write("rfc.pub.pem", kRfc8032Public));
  EXPECT_EQ(c.status, SignatureStatus::kValid) << c.message;
}

TEST_F(SignatureTest, OnlyObjectsCanBeSigned) {
  Json list = Json::array();
  EXPECT_THROW(sign_certificate(list, keypair("k")), InputError);
  EXPECT_EQ(check_signature(list, std::nullopt).status, SignatureStatus::kUnsigned);
}

}  // namespace
}  // namespace mcv::verify
