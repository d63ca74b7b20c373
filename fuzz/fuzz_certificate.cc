// Fuzzer of certificate files as `mcverify check` reads them: the JSON file (read_json_file), the independent
// checker (check_certificate, with design and task texts so the hash comparison runs), the obligations read back
// (certificate_obligations) and the content hash of replay determinism (certificate_content_sha256).

#include "fuzz/fuzz_util.h"
#include "verify/certificate.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static mcv::fuzz::InputFile file(".certificate.json");
  try {
    const std::string& path = file.write(mcv::fuzz::text_of(data, size));
    const mcv::Json cert = mcv::read_json_file(path);
    try {
      (void)mcv::verify::check_certificate(cert, path, std::string("design\n"), std::string("task\n")).to_json();
    } catch (const mcv::Error&) {
    }
    try {
      (void)mcv::verify::certificate_obligations(cert, path);
    } catch (const mcv::Error&) {
    }
    (void)mcv::verify::certificate_content_sha256(cert);
  } catch (const mcv::Error&) {
  }
  return 0;
}
