#include "cli/arguments.h"

#include <charconv>
#include <cmath>

namespace countershade::cli {

Arguments::Arguments(Args args) : items_(args.begin(), args.end()) {}

std::optional<std::string> Arguments::value(std::string_view name) {
  for (std::size_t i = 0; i < items_.size(); ++i) {
    const std::string& item = items_[i];
    if (item == name) {
      if (i + 1 >= items_.size()) throw UsageError(std::string(name) + " needs a value");
      std::string v = items_[i + 1];
      items_.erase(items_.begin() + static_cast<long>(i),
                   items_.begin() + static_cast<long>(i) + 2);
      return v;
    }
    if (item.size() > name.size() && item.compare(0, name.size(), name) == 0 &&
        item[name.size()] == '=') {
      std::string v = item.substr(name.size() + 1);
      items_.erase(items_.begin() + static_cast<long>(i));
      return v;
    }
  }
  return std::nullopt;
}

bool Arguments::flag(std::string_view name) {
  for (std::size_t i = 0; i < items_.size(); ++i) {
    if (items_[i] == name) {
      items_.erase(items_.begin() + static_cast<long>(i));
      return true;
    }
  }
  return false;
}

std::vector<std::string> Arguments::positionals() {
  for (const auto& item : items_) {
    if (item.size() > 1 && item[0] == '-' && !std::isdigit(static_cast<unsigned char>(item[1])))
      throw UsageError("unknown option " + item);
  }
  return items_;
}

double Arguments::to_number(const std::string& text, std::string_view flag) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
    throw UsageError(std::string(flag) + ": '" + text + "' is not a number");
  return v;
}

long long Arguments::to_integer(const std::string& text, std::string_view flag) {
  long long v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    throw UsageError(std::string(flag) + ": '" + text + "' is not an integer");
  return v;
}

Vec3f Arguments::to_vector(const std::string& text, std::string_view flag) {
  Vec3f v;
  std::size_t start = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', start);
    if ((i < 2) != (comma != std::string::npos))
      throw UsageError(std::string(flag) + ": expected three comma-separated numbers, got '" +
                       text + "'");
    v[i] = static_cast<float>(to_number(text.substr(start, comma - start), flag));
    start = comma + 1;
  }
  return v;
}

Color3f Arguments::to_color(const std::string& text, std::string_view flag) {
  const Vec3f v = to_vector(text, flag);
  return {v.x, v.y, v.z};
}

}  // namespace countershade::cli
