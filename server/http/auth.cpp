#include "server/http/auth.h"

#include "server/http/sha256.h"

namespace countershade::server {

bool constant_time_equal(const unsigned char* a, const unsigned char* b, std::size_t size) {
  unsigned char difference = 0;
  for (std::size_t i = 0; i < size; ++i) difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  return difference == 0;
}

Authenticator::Authenticator(const std::vector<std::string>& tokens) {
  for (const auto& token : tokens) digests_.push_back(sha256_digest(token));
}

bool Authenticator::matches(std::string_view token) const {
  const auto digest = sha256_digest(token);
  // Every configured token is compared, so the time does not tell which one matched.
  bool any = false;
  for (const auto& known : digests_) {
    any |= constant_time_equal(known.data(), digest.data(), digest.size());
  }
  return any;
}

bool Authenticator::allows(std::string_view authorization, std::string_view api_key) const {
  if (!required()) return true;
  constexpr std::string_view bearer = "Bearer ";
  if (authorization.size() > bearer.size() && authorization.substr(0, bearer.size()) == bearer) {
    if (matches(authorization.substr(bearer.size()))) return true;
  }
  return !api_key.empty() && matches(api_key);
}

}  // namespace countershade::server
