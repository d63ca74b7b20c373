#pragma once
#include <string>

namespace mcv {

// SHA-256 of the bytes of `data`, as 64 lowercase hex digits (OpenSSL EVP).
std::string sha256_hex(const std::string& data);

}  // namespace mcv
