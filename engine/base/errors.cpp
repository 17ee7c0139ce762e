#include "engine/base/errors.h"

#include <cstdio>

namespace countershade {
namespace {

std::string located(const MeshFormatError::Location& where, const std::string& what) {
  std::string text = where.file;
  if (where.line) text += ":" + std::to_string(*where.line);
  if (where.offset) text += ": byte " + std::to_string(*where.offset);
  return text + ": " + what;
}

std::string millimetres(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f", value);
  return buffer;
}

}  // namespace

MeshFormatError::MeshFormatError(Location where, const std::string& what)
    : Error(located(where, what)), where_(std::move(where)) {}

TextureImageError::TextureImageError(Location where, std::string image, std::string field,
                                     const std::string& why)
    : MeshFormatError(std::move(where), field + ": image '" + image + "': " + why),
      image_(std::move(image)),
      field_(std::move(field)) {}

ParamError::ParamError(std::string key, const std::string& what)
    : Error("parameter '" + key + "': " + what), key_(std::move(key)) {}

ReportError::ReportError(std::string key, const std::string& what)
    : Error("report: " + (key.empty() ? std::string() : key + ": ") + what), key_(std::move(key)) {}

DoesNotFitError::DoesNotFitError(char axis, double size_mm, double limit_mm)
    : Error(std::string("part does not fit the build volume: ") + axis + " is " +
            millimetres(size_mm) + " mm, the limit is " + millimetres(limit_mm) + " mm (" +
            millimetres(size_mm - limit_mm) + " mm too large)"),
      axis_(axis),
      size_mm_(size_mm),
      limit_mm_(limit_mm) {}

}  // namespace countershade
