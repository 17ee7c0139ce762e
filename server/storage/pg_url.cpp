#include "server/storage/pg_url.h"

#include <libpq-fe.h>

namespace countershade::pg {

bool is_postgresql_url(const std::string& text) {
  return text.starts_with("postgresql://") || text.starts_with("postgres://");
}

std::optional<std::string> url_problem(const std::string& url) {
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(url.c_str(), &error);
  if (options != nullptr) {
    PQconninfoFree(options);
    return std::nullopt;
  }
  std::string message = error != nullptr ? error : "cannot parse the URL";
  PQfreemem(error);
  while (!message.empty() && message.back() == '\n') message.pop_back();
  return message;
}

std::string redact_url(const std::string& url) {
  // scheme://user:password@host...: the password runs from the first ':' after the scheme to
  // the last '@' before the path.
  const auto scheme_end = url.find("://");
  if (scheme_end == std::string::npos) return url;
  const auto authority = scheme_end + 3;
  const auto path = url.find_first_of("/?", authority);
  const auto at = url.rfind('@', path == std::string::npos ? url.size() : path);
  if (at == std::string::npos || at < authority) return url;
  const auto colon = url.find(':', authority);
  if (colon == std::string::npos || colon > at) return url;
  return url.substr(0, colon + 1) + "***" + url.substr(at);
}

}  // namespace countershade::pg
