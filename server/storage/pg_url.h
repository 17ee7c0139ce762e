#pragma once
// The `store` setting's PostgreSQL URLs, checked and shown without their password.

#include <optional>
#include <string>

namespace countershade::pg {

/// "postgresql://..." or "postgres://..." (libpq's URI forms).
bool is_postgresql_url(const std::string& text);
/// Why libpq cannot parse the URL, nullopt when it can (nothing is connected).
std::optional<std::string> url_problem(const std::string& url);
/// The URL with any password replaced by "***", for messages and logs.
std::string redact_url(const std::string& url);

}  // namespace countershade::pg
