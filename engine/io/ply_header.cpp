// The PLY header: format line, elements and their properties, read line by line and checked
// before the body is touched.
#include "engine/io/detail/ply_header.h"

#include <optional>
#include <string_view>
#include <utility>

#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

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

/// "format ascii|binary_little_endian|binary_big_endian 1.0": the encoding.
void parse_format(Tokens& tokens, const TextScanner& scan, PlyHeader& header) {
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
}

/// "element NAME COUNT", remembered with its header line for later messages.
PlyElement parse_element(Tokens& tokens, const TextScanner& scan) {
  PlyElement element;
  std::string_view name, count;
  if (!tokens.next(name) || !tokens.next(count)) scan.fail("element line needs a name and a count");
  if (!parse_integer(count, element.count)) {
    scan.fail("element count " + quoted(count) + " is not a non-negative integer");
  }
  element.name = std::string(name);
  element.line = scan.line();
  return element;
}

const PlyProperty* find_property(const PlyElement& element, std::string_view name) {
  for (const PlyProperty& property : element.properties) {
    if (property.name == name) return &property;
  }
  return nullptr;
}

/// The vertex element: positions (required), colours, and with keep_fields every other scalar
/// property as a field. Returns whether all three colour channels are there.
bool assign_vertex_roles(PlyElement& element, std::string_view source, bool keep_fields) {
  static constexpr std::pair<std::string_view, Role> kRoles[] = {{"x", Role::x},
                                                                 {"y", Role::y},
                                                                 {"z", Role::z},
                                                                 {"red", Role::red},
                                                                 {"green", Role::green},
                                                                 {"blue", Role::blue},
                                                                 {"diffuse_red", Role::red},
                                                                 {"diffuse_green", Role::green},
                                                                 {"diffuse_blue", Role::blue}};
  element.kind = ElementKind::vertex;
  int channels = 0;
  std::size_t fields = 0;
  for (PlyProperty& property : element.properties) {
    for (const auto& [name, role] : kRoles) {
      if (property.name == name && !property.is_list) property.role = role;
    }
    if (property.role == Role::red || property.role == Role::green || property.role == Role::blue) {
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
  if (element.count > std::numeric_limits<std::uint32_t>::max()) {
    fail_at_line(
        source, element.line,
        "more than 4294967295 vertices (" + std::to_string(element.count) + ") cannot be indexed");
  }
  return channels == 3;
}

/// A face or tristrips element: its first list named vertex_indices (or vertex_index).
void assign_face_roles(PlyElement& element, std::string_view source) {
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

/// Gives each property of the known elements its role and checks what they must contain.
void assign_roles(PlyHeader& header, std::string_view source, bool keep_fields) {
  bool seen_vertex = false;
  for (PlyElement& element : header.elements) {
    if (element.name == "vertex") {
      if (seen_vertex) fail_at_line(source, element.line, "second 'vertex' element");
      seen_vertex = true;
      header.has_colors = assign_vertex_roles(element, source, keep_fields);
      header.vertex_count = element.count;
    } else if (element.name == "face" || element.name == "tristrips") {
      assign_face_roles(element, source);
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

}  // namespace

PlyHeader parse_ply_header(const ParseInput& input, bool keep_fields) {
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
      parse_format(tokens, scan, header);
      have_format = true;
    } else if (keyword == "element") {
      header.elements.push_back(parse_element(tokens, scan));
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

}  // namespace countershade::detail
