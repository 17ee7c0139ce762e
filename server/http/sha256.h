#pragma once
// SHA-256 (OpenSSL's EVP), incrementally for uploads streamed to disk.

#include <array>
#include <span>
#include <string>
#include <string_view>

struct evp_md_ctx_st;

namespace countershade::server {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void update(std::span<const char> bytes);
  /// The digest as 64 lower-case hex digits; call once.
  std::string hex_digest();

 private:
  evp_md_ctx_st* context_;
};

std::array<unsigned char, 32> sha256_digest(std::string_view bytes);

}  // namespace countershade::server
