#pragma once
// A small flag reader for the subcommands: `--name value`, `--name=value` and `--switch`,
// with errors that name the flag. Exits through UsageError (exit code 2).

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "cli/commands.h"
#include "engine/base/color.h"
#include "engine/base/vec3.h"

namespace countershade::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Arguments {
 public:
  explicit Arguments(Args args);

  /// Takes the value of --name if present (removing it), e.g. value("--rays").
  std::optional<std::string> value(std::string_view name);
  /// True if the switch is present (removing it).
  bool flag(std::string_view name);
  /// The positional arguments left; throws UsageError for leftover flags.
  std::vector<std::string> positionals();

  static double to_number(const std::string& text, std::string_view flag);
  static long long to_integer(const std::string& text, std::string_view flag);
  /// "x,y,z" into three numbers.
  static Vec3f to_vector(const std::string& text, std::string_view flag);
  static Color3f to_color(const std::string& text, std::string_view flag);

 private:
  std::vector<std::string> items_;
};

}  // namespace countershade::cli
