#pragma once
// IoError for a failed system call, naming the action, the path and the OS's reason
// ("No space left on device"). std::error_code's message is thread-safe, unlike strerror.

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include "engine/base/errors.h"

namespace countershade::detail {

inline IoError os_error(std::string_view action, const std::filesystem::path& path, int error) {
  return IoError(std::string(action) + " " + path.string() + ": " +
                 std::error_code(error, std::generic_category()).message());
}

}  // namespace countershade::detail
