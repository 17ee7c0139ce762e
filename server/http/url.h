#pragma once
// Request targets: "/api/v1/jobs?state=queued&limit=10" into a path and decoded query.

#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace countershade::server {

struct Target {
  std::string path;
  std::map<std::string, std::string> query;  // percent-decoded; the last value of a key wins

  std::optional<std::string> get(const std::string& key) const;
};

/// Throws std::invalid_argument on a malformed percent escape.
Target parse_target(std::string_view target);
std::string percent_decode(std::string_view text, bool plus_is_space);

}  // namespace countershade::server
