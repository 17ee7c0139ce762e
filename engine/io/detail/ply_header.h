#pragma once
// Internal to the PLY reader: the header of a PLY file as the body reader needs it (elements,
// their properties with the role each plays, the encoding and where the body starts), and the
// parser that checks it against the file size before anything is allocated.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "engine/io/detail/parse_input.h"

namespace countershade::detail {

enum class PlyType : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

inline std::size_t type_size(PlyType type) {
  switch (type) {
    case PlyType::int8:
    case PlyType::uint8:
      return 1;
    case PlyType::int16:
    case PlyType::uint16:
      return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32:
      return 4;
    case PlyType::float64:
      return 8;
  }
  return 1;
}

inline bool is_integer(PlyType type) {
  return type != PlyType::float32 && type != PlyType::float64;
}

/// The value an integer colour channel of this type takes at full intensity.
inline double full_scale(PlyType type) {
  switch (type) {
    case PlyType::int8:
      return std::numeric_limits<std::int8_t>::max();
    case PlyType::uint8:
      return std::numeric_limits<std::uint8_t>::max();
    case PlyType::int16:
      return std::numeric_limits<std::int16_t>::max();
    case PlyType::uint16:
      return std::numeric_limits<std::uint16_t>::max();
    case PlyType::int32:
      return std::numeric_limits<std::int32_t>::max();
    case PlyType::uint32:
      return std::numeric_limits<std::uint32_t>::max();
    case PlyType::float32:
    case PlyType::float64:
      return 1.0;
  }
  return 1.0;
}

inline bool fits_type(std::int64_t value, PlyType type) {
  switch (type) {
    case PlyType::int8:
      return value >= INT8_MIN && value <= INT8_MAX;
    case PlyType::uint8:
      return value >= 0 && value <= UINT8_MAX;
    case PlyType::int16:
      return value >= INT16_MIN && value <= INT16_MAX;
    case PlyType::uint16:
      return value >= 0 && value <= UINT16_MAX;
    case PlyType::int32:
      return value >= INT32_MIN && value <= INT32_MAX;
    case PlyType::uint32:
      return value >= 0 && value <= UINT32_MAX;
    case PlyType::float32:
    case PlyType::float64:
      return true;
  }
  return false;
}

/// What the reader does with a property's values.
enum class Role : std::uint8_t { skip, x, y, z, red, green, blue, indices, field };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  // of the value, or of a list's items
  bool is_list = false;
  PlyType count_type = PlyType::uint8;
  Role role = Role::skip;
  std::size_t field_slot = 0;  // for Role::field
};

enum class ElementKind { other, vertex, face, tristrips };

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::uint64_t line = 0;  // header line that declares it
  ElementKind kind = ElementKind::other;
};

struct PlyHeader {
  bool binary = false;
  std::endian order = std::endian::little;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
  std::uint64_t vertex_count = 0;
  bool has_colors = false;
};

/// Parses and checks the header: every element and property declared, the vertex and face
/// elements with what they must contain, and counts that the bytes after end_header can hold.
/// keep_fields gives the other scalar vertex properties Role::field. Throws ParseError with the
/// header line.
PlyHeader parse_ply_header(const ParseInput& input, bool keep_fields);

}  // namespace countershade::detail
