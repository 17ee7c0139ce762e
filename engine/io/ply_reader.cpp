// PLY: ascii and binary (both byte orders). The header (ply_header.cpp) is parsed and checked
// against the file size before anything is allocated; the body is then walked by one element
// reader templated on the value source (binary cursor or ascii tokens), so both encodings share
// every check.
#include "engine/io/detail/ply_reader.h"

#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "engine/io/detail/binary_cursor.h"
#include "engine/io/detail/ply_header.h"
#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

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
  const PlyHeader header = parse_ply_header(input, fields != nullptr);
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
  const PlyHeader header = parse_ply_header(input, false);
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
