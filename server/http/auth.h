#pragma once
// API tokens: `Authorization: Bearer T` or `X-Api-Key: T` (OctoPrint's header). Tokens are
// compared through their SHA-256 digests in constant time, so neither the length nor the
// first differing byte of a guess shows in the timing. Tokens are never logged.

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace countershade::server {

class Authenticator {
 public:
  explicit Authenticator(const std::vector<std::string>& tokens);
  bool required() const { return !digests_.empty(); }
  /// True when auth is off, or one of the header values carries a configured token.
  bool allows(std::string_view authorization, std::string_view api_key) const;

 private:
  bool matches(std::string_view token) const;
  std::vector<std::array<unsigned char, 32>> digests_;
};

/// Both buffers have the same size; the time taken does not depend on their contents.
bool constant_time_equal(const unsigned char* a, const unsigned char* b, std::size_t size);

}  // namespace countershade::server
