// Inputs found by the libFuzzer targets (fuzz/) that once crashed verify/: each must now be handled cleanly.

#include <gtest/gtest.h>

#include "core/error.h"
#include "verify/certificate.h"

namespace mcv::verify {
namespace {

// fuzz_certificate: certificate_content_sha256 erased "created" from whatever JSON it was given, and nlohmann
// throws type_error (307) for erase on a number, which escaped as an "internal error".
TEST(FuzzRegression, ContentHashOfAnyJsonValue) {
  for (const Json& j : {Json(3), Json("text"), Json::array({1, 2}), Json(nullptr), Json(true)}) {
    EXPECT_EQ(certificate_content_sha256(j).size(), 64u) << j.dump();
    EXPECT_THROW(check_certificate(j, "cert.json"), InputError) << j.dump();
  }
  // The volatile fields are still left out of an object's hash.
  const Json a = {{"created", "2026-01-01T00:00:00Z"}, {"status", "certified"}};
  const Json b = {{"created", "2027-01-01T00:00:00Z"}, {"status", "certified"}};
  EXPECT_EQ(certificate_content_sha256(a), certificate_content_sha256(b));
}

}  // namespace
}  // namespace mcv::verify
