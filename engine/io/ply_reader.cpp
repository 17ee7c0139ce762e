// PLY: ascii and binary (both byte orders). The header is parsed and checked against the file
// size before anything is allocated; the body is then walked by one element reader templated on
// the value source (binary cursor or ascii tokens), so both encodings share every check.

#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "engine/io/detail/binary_cursor.h"
#include "engine/io/detail/mesh_parsers.h"
#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

enum class PlyType : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

std::optional<PlyType> type_from_name(std::string_view name) {
  static constexpr std::pair<std::string_view, PlyType> kNames[] = {
      {"char", PlyType::int8},      {"int8", PlyType::int8},       {"uchar", PlyType::uint8},
      {"uint8", PlyType::uint8},    {"short", PlyType::int16},     {"int16", PlyType::int16},
      {"ushort", PlyType::uint16},  {"uint16", PlyType::uint16},   {"int", PlyType::int32},
      {"int32", PlyType::int32},    {"uint", PlyType::uint32},     {"uint32", PlyType::uint32},
      {"float", PlyType::float32},  {"float32", PlyType::float32}, {"double", PlyType::float64},
      {"float64", PlyType::float64}};
  for (const auto& [text, type] : kNames) {
    if (text == name) return type;
  }
  return std::nullopt;
}

std::size_t type_size(PlyType type) {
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

bool is_integer(PlyType type) {
  return type != PlyType::float32 && type != PlyType::float64;
}

/// The value an integer colour channel of this type takes at full intensity.
double full_scale(PlyType type) {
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

bool fits_type(std::int64_t value, PlyType type) {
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

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

PlyProperty parse_property(Tokens& tokens, const TextScanner& scan) {
  PlyProperty property;
  std::string_view word;
  if (!tokens.next(word)) scan.fail("property line without a type");
  if (word == "list") {
    std::string_view count_name, item_name;
    if (!tokens.next(count_name) || !tokens.next(item_name)) {
      scan.fail("list property needs a count type and an item type");
    }
    const auto count_type = type_from_name(count_name);
    const auto item_type = type_from_name(item_name);
    if (!count_type) scan.fail("unknown list count type " + quoted(count_name));
    if (!item_type) scan.fail("unknown list item type " + quoted(item_name));
    if (!is_integer(*count_type))
      scan.fail("list count type " + quoted(count_name) + " is not an integer type");
    property.is_list = true;
    property.count_type = *count_type;
    property.type = *item_type;
  } else {
    const auto type = type_from_name(word);
    if (!type) scan.fail("unknown property type " + quoted(word));
    property.type = *type;
  }
  std::string_view name;
  if (!tokens.next(name)) scan.fail("property without a name");
  property.name = std::string(name);
  return property;
}

const PlyProperty* find_property(const PlyElement& element, std::string_view name) {
  for (const PlyProperty& property : element.properties) {
    if (property.name == name) return &property;
  }
  return nullptr;
}

/// Gives each property of the known elements its role and checks what they must contain.
void assign_roles(PlyHeader& header, std::string_view source, bool keep_fields) {
  bool seen_vertex = false;
  for (PlyElement& element : header.elements) {
    if (element.name == "vertex") {
      if (seen_vertex) fail_at_line(source, element.line, "second 'vertex' element");
      seen_vertex = true;
      element.kind = ElementKind::vertex;
      static constexpr std::pair<std::string_view, Role> kRoles[] = {{"x", Role::x},
                                                                     {"y", Role::y},
                                                                     {"z", Role::z},
                                                                     {"red", Role::red},
                                                                     {"green", Role::green},
                                                                     {"blue", Role::blue},
                                                                     {"diffuse_red", Role::red},
                                                                     {"diffuse_green", Role::green},
                                                                     {"diffuse_blue", Role::blue}};
      int channels = 0;
      std::size_t fields = 0;
      for (PlyProperty& property : element.properties) {
        for (const auto& [name, role] : kRoles) {
          if (property.name == name && !property.is_list) property.role = role;
        }
        if (property.role == Role::red || property.role == Role::green ||
            property.role == Role::blue) {
          ++channels;
        }
        if (property.role == Role::skip && !property.is_list && keep_fields) {
          property.role = Role::field;
          property.field_slot = fields++;
        }
      }
      for (const char* axis : {"x", "y", "z"}) {
        const PlyProperty* property = find_property(element, axis);
        if (!property || property->is_list) {
          fail_at_line(source, element.line,
                       std::string("'vertex' element has no scalar property '") + axis + "'");
        }
      }
      header.has_colors = channels == 3;
      header.vertex_count = element.count;
      if (element.count > std::numeric_limits<std::uint32_t>::max()) {
        fail_at_line(source, element.line,
                     "more than 4294967295 vertices (" + std::to_string(element.count) +
                         ") cannot be indexed");
      }
    } else if (element.name == "face" || element.name == "tristrips") {
      element.kind = element.name == "face" ? ElementKind::face : ElementKind::tristrips;
      bool found = false;
      for (PlyProperty& property : element.properties) {
        if ((property.name == "vertex_indices" || property.name == "vertex_index") &&
            property.is_list && !found) {
          if (!is_integer(property.type)) {
            fail_at_line(source, element.line,
                         "vertex indices of '" + element.name + "' are not of an integer type");
          }
          property.role = Role::indices;
          found = true;
        }
      }
      if (!found) {
        fail_at_line(source, element.line,
                     "'" + element.name + "' element has no 'vertex_indices' list");
      }
    }
  }
}

/// Fewest bytes one element can take in the body: exact for fixed-size binary records; for
/// ascii, one digit and one separator per value.
std::size_t min_element_bytes(const PlyElement& element, bool binary) {
  std::size_t bytes = 0;
  for (const PlyProperty& property : element.properties) {
    if (!binary) {
      bytes += 2;
    } else {
      bytes += property.is_list ? type_size(property.count_type) : type_size(property.type);
    }
  }
  return bytes;
}

/// Rejects headers whose declared counts cannot fit the bytes that follow end_header.
void check_counts_against_size(const PlyHeader& header, std::uint64_t file_size,
                               std::string_view source) {
  // The last ascii value may end the file without a separator.
  std::uint64_t left = file_size - header.body_offset + (header.binary ? 0 : 1);
  for (const PlyElement& element : header.elements) {
    const std::size_t each = min_element_bytes(element, header.binary);
    if (each == 0 || element.count == 0) continue;
    if (element.count > left / each) {
      fail_at_line(source, element.line,
                   "header declares " + std::to_string(element.count) + " " +
                       detail::quoted(element.name) + " elements of at least " +
                       std::to_string(each) + " bytes each, but only " +
                       std::to_string(file_size - header.body_offset) +
                       " bytes follow end_header (truncated file or corrupt header)");
    }
    left -= element.count * each;
  }
}

PlyHeader parse_header(const ParseInput& input, bool keep_fields) {
  TextScanner scan(input.text(), input.name);
  std::string_view line;
  if (!scan.next_line(line) || trimmed(line) != "ply") {
    scan.fail("not a PLY file: the first line must be 'ply'");
  }
  PlyHeader header;
  bool have_format = false;
  for (;;) {
    if (!scan.next_line(line)) {
      if (input.bytes.size() < input.file_size) {
        scan.fail("no end_header within the first " + std::to_string(input.bytes.size()) +
                  " bytes");
      }
      scan.fail("header has no end_header line");
    }
    Tokens tokens(line);
    std::string_view keyword;
    if (!tokens.next(keyword) || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") break;
    if (keyword == "format") {
      std::string_view encoding;
      if (!tokens.next(encoding)) scan.fail("format line without an encoding");
      if (encoding == "ascii") {
        header.binary = false;
      } else if (encoding == "binary_little_endian") {
        header.binary = true;
        header.order = std::endian::little;
      } else if (encoding == "binary_big_endian") {
        header.binary = true;
        header.order = std::endian::big;
      } else {
        scan.fail("unknown PLY format " + quoted(encoding));
      }
      have_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      std::string_view name, count;
      if (!tokens.next(name) || !tokens.next(count))
        scan.fail("element line needs a name and a count");
      if (!parse_integer(count, element.count)) {
        scan.fail("element count " + quoted(count) + " is not a non-negative integer");
      }
      element.name = std::string(name);
      element.line = scan.line();
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) scan.fail("property declared before any element");
      header.elements.back().properties.push_back(parse_property(tokens, scan));
    } else {
      scan.fail("unknown header line starting with " + quoted(keyword));
    }
  }
  if (!have_format) scan.fail("header has no format line");
  header.body_offset = scan.offset();
  assign_roles(header, input.name, keep_fields);
  check_counts_against_size(header, input.file_size, input.name);
  return header;
}

double load_real(const std::byte* p, PlyType type, std::endian order) {
  switch (type) {
    case PlyType::int8:
      return load<std::int8_t>(p, order);
    case PlyType::uint8:
      return load<std::uint8_t>(p, order);
    case PlyType::int16:
      return load<std::int16_t>(p, order);
    case PlyType::uint16:
      return load<std::uint16_t>(p, order);
    case PlyType::int32:
      return load<std::int32_t>(p, order);
    case PlyType::uint32:
      return load<std::uint32_t>(p, order);
    case PlyType::float32:
      return load<float>(p, order);
    case PlyType::float64:
      return load<double>(p, order);
  }
  return 0.0;
}

/// "'vertex' 12: ", the prefix of a message about one element.
std::string element_context(const PlyElement* element, std::uint64_t index) {
  return element ? detail::quoted(element->name) + " " + std::to_string(index) + ": "
                 : std::string();
}

std::string list_past_end(const PlyProperty& property, std::int64_t count) {
  return "list of " + std::to_string(count) + " items of property " +
         detail::quoted(property.name) + " runs past the end of the file (truncated)";
}

/// Values of a binary body. fail() points at the start of the value read last.
class BinarySource {
 public:
  BinarySource(const ParseInput& input, std::size_t offset, std::endian order)
      : cursor_(input.bytes, input.name, offset), order_(order) {}

  std::size_t offset() const { return cursor_.offset(); }
  std::size_t remaining() const { return cursor_.remaining(); }
  const std::byte* here() const { return cursor_.here(); }
  std::endian order() const { return order_; }
  void advance(std::size_t bytes) { cursor_.advance(bytes); }
  void set_context(const PlyElement& element, std::uint64_t index) {
    element_ = &element;
    index_ = index;
  }

  double real(PlyType type) {
    value_start_ = cursor_.offset();
    const std::size_t size = type_size(type);
    require(size);
    const std::byte* p = cursor_.here();
    cursor_.advance(size);
    return load_real(p, type, order_);
  }
  /// Index and count types are integers (checked in the header); a double holds any of them.
  std::int64_t integer(PlyType type) { return static_cast<std::int64_t>(real(type)); }
  void skip(PlyType type) {
    value_start_ = cursor_.offset();
    require(type_size(type));
    cursor_.advance(type_size(type));
  }
  /// Reads a list's count and checks that its items fit in the rest of the file.
  std::uint64_t list_count(const PlyProperty& property) {
    const std::int64_t count = integer(property.count_type);
    if (count < 0) fail("negative list length " + std::to_string(count));
    const std::size_t item = type_size(property.type);
    if (static_cast<std::uint64_t>(count) > cursor_.remaining() / item) {
      fail(list_past_end(property, count));
    }
    return static_cast<std::uint64_t>(count);
  }
  void skip_items(const PlyProperty& property, std::uint64_t count) {
    cursor_.take(static_cast<std::size_t>(count) * type_size(property.type), "");
  }

  [[noreturn]] void fail(const std::string& message) const {
    cursor_.fail_at(value_start_, where() + message);
  }

 private:
  void require(std::size_t bytes) {
    if (cursor_.remaining() < bytes) fail("file ends in the middle of the data (truncated)");
  }
  std::string where() const { return element_context(element_, index_); }

  BinaryCursor cursor_;
  std::endian order_;
  std::size_t value_start_ = 0;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

/// Values of an element whose properties all have fixed sizes, read straight out of its
/// records: one bounds check for the whole element instead of one per value.
class FixedRecordSource {
 public:
  FixedRecordSource(const ParseInput& input, BinarySource& body, const PlyElement& element,
                    std::size_t stride)
      : name_(input.name),
        base_(body.here()),
        base_offset_(body.offset()),
        stride_(stride),
        order_(body.order()) {
    if (element.count > body.remaining() / stride) body.fail("truncated element data");
  }

  std::size_t offset() const { return base_offset_ + index_ * stride_ + pos_; }
  void set_context(const PlyElement& element, std::uint64_t index) {
    element_ = &element;
    index_ = static_cast<std::size_t>(index);
    pos_ = 0;
  }
  double real(PlyType type) {
    value_start_ = pos_;
    const std::byte* p = base_ + index_ * stride_ + pos_;
    pos_ += type_size(type);
    return load_real(p, type, order_);
  }
  void skip(PlyType type) { pos_ += type_size(type); }
  std::uint64_t list_count(const PlyProperty&) { throw std::logic_error("list in fixed record"); }
  void skip_items(const PlyProperty&, std::uint64_t) {}

  [[noreturn]] void fail(const std::string& message) const {
    throw MeshFormatError(
        {std::string(name_), std::nullopt, base_offset_ + index_ * stride_ + value_start_},
        element_context(element_, index_) + message);
  }

 private:
  std::string_view name_;
  const std::byte* base_;
  std::size_t base_offset_;
  std::size_t stride_;
  std::endian order_;
  std::size_t index_ = 0;
  std::size_t pos_ = 0;
  std::size_t value_start_ = 0;
  const PlyElement* element_ = nullptr;
};

/// The record size of an element without lists, or 0 when it has lists.
std::size_t fixed_record_bytes(const PlyElement& element) {
  std::size_t bytes = 0;
  for (const PlyProperty& property : element.properties) {
    if (property.is_list) return 0;
    bytes += type_size(property.type);
  }
  return bytes;
}

/// Values of an ascii body, blank-separated across lines. fail() points at the current line.
class AsciiSource {
 public:
  AsciiSource(const ParseInput& input, std::size_t offset, std::uint64_t header_lines)
      : scan_(input.text().substr(offset), input.name),
        body_offset_(offset),
        header_lines_(header_lines) {}

  std::size_t offset() const { return body_offset_ + scan_.offset(); }
  void set_context(const PlyElement& element, std::uint64_t index) {
    element_ = &element;
    index_ = index;
  }

  double real(PlyType type) {
    const std::string_view text = token();
    if (is_integer(type)) return static_cast<double>(checked_integer(text, type));
    double value;
    if (!parse_real(text, value)) fail("expected a number, found " + quoted(text));
    return value;
  }
  std::int64_t integer(PlyType type) { return checked_integer(token(), type); }
  void skip(PlyType type) { real(type); }
  std::uint64_t list_count(const PlyProperty& property) {
    const std::int64_t count = integer(property.count_type);
    if (count < 0) fail("negative list length " + std::to_string(count));
    // Each item needs at least a digit and a separator.
    const std::size_t left = body_size() - scan_.offset() + 1;
    if (static_cast<std::uint64_t>(count) > left / 2) fail(list_past_end(property, count));
    return static_cast<std::uint64_t>(count);
  }
  void skip_items(const PlyProperty& property, std::uint64_t count) {
    for (std::uint64_t i = 0; i < count; ++i) real(property.type);
  }

  [[noreturn]] void fail(const std::string& message) const {
    fail_at_line(scan_.source_name(), header_lines_ + std::max<std::uint64_t>(scan_.line(), 1),
                 where() + message);
  }

 private:
  std::string_view token() {
    std::string_view text;
    if (!scan_.next_token(text)) fail("file ends in the middle of the data (truncated)");
    return text;
  }
  std::int64_t checked_integer(std::string_view text, PlyType type) {
    std::int64_t value;
    if (!parse_integer(text, value)) fail("expected an integer, found " + quoted(text));
    if (!fits_type(value, type)) fail("value " + quoted(text) + " is out of its type's range");
    return value;
  }
  std::size_t body_size() const { return scan_.size(); }
  std::string where() const { return element_context(element_, index_); }

  TextScanner scan_;
  std::size_t body_offset_;
  std::uint64_t header_lines_;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

constexpr std::uint32_t kRestart = std::numeric_limits<std::uint32_t>::max();

/// Triangles of a strip list with -1 restarts. Every other triangle is flipped so that all
/// keep the strip's orientation; triangles with a repeated corner are the strip's turns, not
/// geometry, and are dropped.
std::size_t append_strips(std::vector<Triangle>& triangles, std::span<const std::uint32_t> strip) {
  std::size_t added = 0;
  std::size_t start = 0;
  for (std::size_t k = 0; k <= strip.size(); ++k) {
    if (k < strip.size() && strip[k] != kRestart) continue;
    for (std::size_t j = start; j + 2 < k; ++j) {
      std::uint32_t a = strip[j], b = strip[j + 1];
      const std::uint32_t c = strip[j + 2];
      if ((j - start) % 2 == 1) std::swap(a, b);
      if (a == b || b == c || a == c) continue;
      triangles.push_back({a, b, c});
      ++added;
    }
    start = k + 1;
  }
  return added;
}

class PlyBodyReader {
 public:
  PlyBodyReader(const ParseInput& input, const PlyHeader& header, ReadResult& result,
                std::vector<VertexFieldValues>* fields)
      : input_(input),
        header_(header),
        total_bytes_(input.bytes.size()),
        result_(result),
        fields_(fields) {}

  template <typename Source>
  void read(Source& source, ReadProgress& progress) {
    for (const PlyElement& element : header_.elements) {
      // An element without properties stores nothing, however many it declares.
      if (element.properties.empty()) continue;
      if constexpr (std::is_same_v<Source, BinarySource>) {
        // Scans store vertices as fixed records; read those without per-value checks.
        const std::size_t stride = fixed_record_bytes(element);
        if (element.kind == ElementKind::vertex && stride > 0) {
          FixedRecordSource records(input_, source, element, stride);
          read_vertices(records, element, progress);
          source.advance(static_cast<std::size_t>(element.count) * stride);
          continue;
        }
      }
      switch (element.kind) {
        case ElementKind::vertex:
          read_vertices(source, element, progress);
          break;
        case ElementKind::face:
        case ElementKind::tristrips:
          read_faces(source, element, progress);
          break;
        case ElementKind::other:
          skip_elements(source, element, progress);
          break;
      }
    }
  }

 private:
  template <typename Source>
  void read_vertices(Source& source, const PlyElement& element, ReadProgress& progress) {
    TriangleMesh& mesh = result_.mesh;
    const std::size_t count = static_cast<std::size_t>(element.count);
    mesh.positions.reserve(count);
    if (header_.has_colors) mesh.colors.reserve(count);
    if (fields_) {
      for (const PlyProperty& property : element.properties) {
        if (property.role == Role::field) {
          fields_->push_back({property.name, {}});
          fields_->back().values.reserve(count);
        }
      }
    }
    for (std::size_t i = 0; i < count; ++i) {
      source.set_context(element, i);
      double xyz[3] = {0, 0, 0};
      float rgb[3] = {0, 0, 0};
      for (const PlyProperty& property : element.properties) {
        switch (property.role) {
          case Role::x:
          case Role::y:
          case Role::z: {
            const double value = source.real(property.type);
            if (!std::isfinite(value) || std::abs(value) > std::numeric_limits<float>::max()) {
              source.fail("coordinate " + property.name + " is not a finite float (" +
                          std::to_string(value) + ")");
            }
            xyz[static_cast<int>(property.role) - static_cast<int>(Role::x)] = value;
            break;
          }
          case Role::red:
          case Role::green:
          case Role::blue: {
            const double value = source.real(property.type) / full_scale(property.type);
            if (!std::isfinite(value)) source.fail("colour " + property.name + " is not finite");
            rgb[static_cast<int>(property.role) - static_cast<int>(Role::red)] =
                static_cast<float>(std::clamp(value, 0.0, 1.0));
            break;
          }
          case Role::field:
            (*fields_)[property.field_slot].values.push_back(
                static_cast<float>(source.real(property.type)));
            break;
          case Role::skip:
          case Role::indices:
            skip_property(source, property);
            break;
        }
      }
      mesh.positions.emplace_back(static_cast<float>(xyz[0]), static_cast<float>(xyz[1]),
                                  static_cast<float>(xyz[2]));
      if (header_.has_colors) mesh.colors.push_back({rgb[0], rgb[1], rgb[2]});
      progress.at(source.offset());
    }
    result_.stats.had_colors = header_.has_colors;
  }

  template <typename Source>
  void read_faces(Source& source, const PlyElement& element, ReadProgress& progress) {
    const bool strips = element.kind == ElementKind::tristrips;
    std::vector<Triangle>& triangles = result_.mesh.triangles;
    // A triangle record needs at least its count and three indices.
    if (!strips) {
      const auto list = std::find_if(element.properties.begin(), element.properties.end(),
                                     [](const PlyProperty& p) { return p.role == Role::indices; });
      const std::size_t triangle_bytes =
          header_.binary ? type_size(list->count_type) + 3 * type_size(list->type) : 8;
      triangles.reserve(triangles.size() +
                        bounded_count(element.count, bytes_left(source), triangle_bytes));
    }
    for (std::uint64_t i = 0; i < element.count; ++i) {
      source.set_context(element, i);
      polygon_.clear();
      for (const PlyProperty& property : element.properties) {
        if (property.role != Role::indices) {
          skip_property(source, property);
          continue;
        }
        const std::uint64_t n = source.list_count(property);
        for (std::uint64_t k = 0; k < n; ++k) {
          const std::int64_t index = source.integer(property.type);
          if (strips && index == -1) {
            polygon_.push_back(kRestart);
          } else if (index < 0 || static_cast<std::uint64_t>(index) >= header_.vertex_count) {
            source.fail("vertex index " + std::to_string(index) + " is out of range (" +
                        std::to_string(header_.vertex_count) + " vertices)");
          } else {
            polygon_.push_back(static_cast<std::uint32_t>(index));
          }
        }
      }
      std::size_t added = 1;
      if (!strips && polygon_.size() == 3) {
        triangles.push_back({polygon_[0], polygon_[1], polygon_[2]});
      } else {
        added = strips ? append_strips(triangles, polygon_) : append_fan(triangles, polygon_);
      }
      if (!strips && added == 0) ++result_.stats.faces_skipped;
      result_.stats.triangles_produced += added;
      ++result_.stats.polygons_read;
      progress.at(source.offset());
    }
  }

  template <typename Source>
  void skip_elements(Source& source, const PlyElement& element, ReadProgress& progress) {
    // Elements without properties take no bytes, so no size check bounds their count: a
    // header declaring 2^64 of them must not cost a loop turn each.
    if (element.properties.empty()) return;
    for (std::uint64_t i = 0; i < element.count; ++i) {
      source.set_context(element, i);
      for (const PlyProperty& property : element.properties) skip_property(source, property);
      progress.at(source.offset());
    }
  }

  template <typename Source>
  static void skip_property(Source& source, const PlyProperty& property) {
    if (property.is_list) {
      source.skip_items(property, source.list_count(property));
    } else {
      source.skip(property.type);
    }
  }

  template <typename Source>
  std::size_t bytes_left(const Source& source) const {
    return total_bytes_ > source.offset() ? total_bytes_ - source.offset() : 0;
  }

 private:
  const ParseInput& input_;
  const PlyHeader& header_;
  std::size_t total_bytes_;
  ReadResult& result_;
  std::vector<VertexFieldValues>* fields_;
  std::vector<std::uint32_t> polygon_;
};

std::uint64_t count_lines(std::string_view text) {
  return static_cast<std::uint64_t>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace

ReadResult read_ply_fields(const ParseInput& input, std::vector<VertexFieldValues>* fields) {
  const PlyHeader header = parse_header(input, fields != nullptr);
  ReadResult result{{}, {MeshFormat::ply}};
  ReadProgress progress(input.control, input.bytes.size());
  PlyBodyReader reader(input, header, result, fields);
  if (header.binary) {
    BinarySource source(input, header.body_offset, header.order);
    reader.read(source, progress);
  } else {
    AsciiSource source(input, header.body_offset,
                       count_lines(input.text().substr(0, header.body_offset)));
    reader.read(source, progress);
  }
  if (result.mesh.triangles.empty()) {
    const PlyElement* vertex = nullptr;
    for (const PlyElement& element : header.elements) {
      if (element.kind == ElementKind::vertex) vertex = &element;
    }
    fail_at_line(input.name, vertex ? vertex->line : 1,
                 vertex ? "no faces: " + std::to_string(vertex->count) +
                              " vertices but no face or tristrips with three distinct corners"
                        : std::string("no 'vertex' element"));
  }
  progress.finish();
  return result;
}

ReadResult read_ply(const ParseInput& input) {
  return read_ply_fields(input, nullptr);
}

MeshHeader probe_ply(const ParseInput& input) {
  const PlyHeader header = parse_header(input, false);
  MeshHeader probed{MeshFormat::ply, std::nullopt, std::nullopt, header.binary};
  std::uint64_t faces = 0;
  bool have_faces = false;
  for (const PlyElement& element : header.elements) {
    if (element.kind == ElementKind::vertex) probed.vertex_count = element.count;
    if (element.kind == ElementKind::face || element.kind == ElementKind::tristrips) {
      faces += element.count;
      have_faces = true;
    }
  }
  if (!probed.vertex_count) fail_at_line(input.name, 1, "no 'vertex' element");
  if (have_faces) probed.face_count = faces;
  return probed;
}

}  // namespace countershade::detail
