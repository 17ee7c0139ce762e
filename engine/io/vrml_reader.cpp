// VRML 2.0 ("#VRML V2.0 utf8", ISO/IEC 14772-1): every IndexedFaceSet of the scene, moved to
// its Shape's place (Transform and grouping nodes applied), merged into one mesh. The files
// engine/io/vrml_writer.cpp writes read back exactly: same vertices in the same order, same
// triangles, same colours.
//
// Read: Group, Transform, Anchor, Collision and Billboard (as a group: it turns only towards a
// viewer) holding Shapes; IndexedFaceSet with Coordinate, Color (per vertex or per face, with
// or without colorIndex) and ccw; DEF and USE. Nodes that hold no geometry (Viewpoint, lights,
// sensors, Script, Background, ...) are skipped whole, and so are fields this reader has no
// use for. Refused with their line: any other geometry (Box, IndexedLineSet, Extrusion, ...),
// Switch, LOD and Inline (which of their parts is meant, or what they hold, is not in the file
// alone), PROTO and EXTERNPROTO.
//
// Colours: a vertex whose corners are given different colours (a colorIndex that says so, or
// per-face colours) becomes one vertex per colour, so that every colour is kept as given. When
// some Shape has a Color node, a Shape without one takes its Material's diffuseColor (VRML's
// default, 0.8 grey, without one); when none has, the mesh has no colours.
#include "engine/io/detail/vrml_reader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "engine/io/detail/text_scanner.h"
#include "engine/io/detail/vrml_lexer.h"

namespace countershade::detail {
namespace {

// --- The scene as parsed -------------------------------------------------------------------

/// Numbers of one field, with the line each run of them started on, so that a bad index or
/// coordinate is reported where it stands.
struct Numbers {
  std::vector<double> values;
  std::vector<std::pair<std::size_t, std::uint64_t>> lines;  // (first index, line)

  void push(double value, std::uint64_t line) {
    if (lines.empty() || lines.back().second != line) lines.emplace_back(values.size(), line);
    values.push_back(value);
  }
  std::uint64_t line_of(std::size_t index) const {
    const auto after =
        std::upper_bound(lines.begin(), lines.end(), index,
                         [](std::size_t i, const auto& run) { return i < run.first; });
    return after == lines.begin() ? 1 : std::prev(after)->second;
  }
};

struct Node;
using NodePtr = std::shared_ptr<const Node>;

struct Field {
  std::uint64_t line = 1;
  Numbers numbers;
  std::optional<bool> boolean;
  std::vector<NodePtr> nodes;  // an SFNode's one node (none for NULL) or an MFNode's
};

struct Node {
  std::string type;
  std::uint64_t line = 1;
  std::map<std::string, Field, std::less<>> fields;  // empty for the types skipped whole

  const Field* field(std::string_view name) const {
    const auto it = fields.find(name);
    return it == fields.end() ? nullptr : &it->second;
  }
  const Node* node(std::string_view name) const {
    const Field* f = field(name);
    return f && !f->nodes.empty() ? f->nodes.front().get() : nullptr;
  }
};

bool is_group(std::string_view type) {
  return type == "Group" || type == "Transform" || type == "Anchor" || type == "Collision" ||
         type == "Billboard";
}

/// The node types whose fields matter here; every other one is skipped whole.
bool is_read(std::string_view type) {
  return is_group(type) || type == "Shape" || type == "Appearance" || type == "Material" ||
         type == "IndexedFaceSet" || type == "Coordinate" || type == "Color";
}

bool looks_numeric(std::string_view word) {
  const char c = word.front();
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.';
}

/// Nesting deeper than this is refused: real scenes nest a few levels, and recursion on a
/// hostile file must not exhaust the stack.
constexpr int kMaxDepth = 256;

class SceneParser {
 public:
  SceneParser(const ParseInput& input, ReadProgress& progress)
      : lex_(input.text(), input.name), progress_(progress) {}

  /// The top level's nodes (header already checked).
  std::vector<NodePtr> parse() {
    std::vector<NodePtr> roots;
    while (lex_.peek().kind != TokenKind::end) {
      if (statement()) continue;
      if (NodePtr node = parse_node(0)) roots.push_back(std::move(node));
    }
    return roots;
  }

  const VrmlLexer& lexer() const { return lex_; }

 private:
  /// ROUTE is skipped; PROTO and EXTERNPROTO are refused. True when one was consumed.
  bool statement() {
    const Token t = lex_.peek();
    if (t.kind != TokenKind::word) return false;
    if (t.text == "PROTO" || t.text == "EXTERNPROTO") {
      lex_.fail(t.line, std::string(t.text) + " is not read (only the standard nodes are)");
    }
    if (t.text != "ROUTE") return false;
    lex_.take();
    for (int k = 0; k < 3; ++k) {
      if (lex_.take().kind != TokenKind::word) lex_.fail(t.line, "ROUTE needs 'a.b TO c.d'");
    }
    return true;
  }

  NodePtr parse_node(int depth) {
    if (depth > kMaxDepth) lex_.fail(lex_.peek().line, "nodes nested too deep");
    Token t = lex_.take();
    if (t.kind != TokenKind::word) lex_.fail(t.line, "expected a node, found " + describe(t));
    if (t.text == "NULL") return nullptr;
    if (t.text == "USE") {
      const Token name = lex_.take();
      const auto it = defs_.find(name.text);
      if (name.kind != TokenKind::word || it == defs_.end()) {
        lex_.fail(name.line, "USE " + describe(name) +
                                 " names no node defined before it (or one of a kind skipped)");
      }
      return it->second;
    }
    std::string_view def;
    if (t.text == "DEF") {
      const Token name = lex_.take();
      if (name.kind != TokenKind::word) lex_.fail(name.line, "DEF needs a name");
      def = name.text;
      t = lex_.take();
      if (t.kind != TokenKind::word) lex_.fail(t.line, "expected a node, found " + describe(t));
    }
    if (t.text == "Switch" || t.text == "LOD" || t.text == "Inline") {
      lex_.fail(t.line, std::string(t.text) +
                            " is not read: which of its parts is meant is not in the file alone");
    }
    if (looks_numeric(t.text) || t.text == "TRUE" || t.text == "FALSE") {
      lex_.fail(t.line, "expected a node, found " + describe(t));
    }
    const Token open = lex_.take();
    if (open.kind != TokenKind::open_brace) {
      lex_.fail(open.line, "expected '{' after " + quoted(t.text) + ", found " + describe(open));
    }
    auto node = std::make_shared<Node>();
    node->type = std::string(t.text);
    node->line = t.line;
    if (is_read(t.text)) {
      body(*node, depth);
    } else {
      skip_to_close(open.line);
    }
    if (!def.empty()) defs_[std::string(def)] = node;
    return node;
  }

  /// Skips a node's body up to its '}', strings and nested brackets included.
  void skip_to_close(std::uint64_t open_line) {
    std::size_t depth = 1;
    while (depth > 0) {
      const Token t = lex_.take();
      if (t.kind == TokenKind::end) lex_.fail(open_line, "'{' not closed before the end");
      if (t.kind == TokenKind::open_brace || t.kind == TokenKind::open_bracket) ++depth;
      if (t.kind == TokenKind::close_brace || t.kind == TokenKind::close_bracket) --depth;
      progress_.at(lex_.offset());
    }
  }

  void body(Node& node, int depth) {
    while (true) {
      const Token& next = lex_.peek();
      if (next.kind == TokenKind::close_brace) {
        lex_.take();
        return;
      }
      if (next.kind == TokenKind::end) {
        lex_.fail(node.line, node.type + " '{' not closed before the end of the file");
      }
      if (statement()) continue;
      const Token name = lex_.take();
      if (name.kind != TokenKind::word || looks_numeric(name.text)) {
        lex_.fail(name.line, "expected a field of " + node.type + ", found " + describe(name));
      }
      Field& field = node.fields[std::string(name.text)];
      field = Field{};
      field.line = name.line;
      value(field, depth);
    }
  }

  /// One field's value: a list in brackets, numbers, a boolean, a string or a node.
  void value(Field& field, int depth) {
    const Token& t = lex_.peek();
    if (t.kind == TokenKind::open_bracket) {
      const std::uint64_t open_line = lex_.take().line;
      while (lex_.peek().kind != TokenKind::close_bracket) {
        if (lex_.peek().kind == TokenKind::end) lex_.fail(open_line, "'[' not closed");
        element(field, depth, true);
      }
      lex_.take();
      return;
    }
    if (t.kind == TokenKind::end) lex_.fail(t.line, "the file ends before a field's value");
    element(field, depth, false);
  }

  /// One element; outside brackets a run of numbers counts as one (an SFVec3f's three).
  void element(Field& field, int depth, bool in_list) {
    const Token& t = lex_.peek();
    if (t.kind == TokenKind::string) {
      lex_.take();
    } else if (t.kind != TokenKind::word) {
      lex_.fail(t.line, "unexpected " + describe(t));
    } else if (looks_numeric(t.text)) {
      do {
        const Token number = lex_.take();
        double v;
        if (!parse_real(number.text, v)) {
          lex_.fail(number.line, "expected a number, found " + quoted(number.text));
        }
        field.numbers.push(v, number.line);
      } while (!in_list && lex_.peek().kind == TokenKind::word && looks_numeric(lex_.peek().text));
      progress_.at(lex_.offset());
    } else if (t.text == "TRUE" || t.text == "FALSE") {
      field.boolean = lex_.take().text == "TRUE";
    } else if (!field.numbers.values.empty()) {
      lex_.fail(t.line, "expected a number, found " + quoted(t.text));
    } else if (!statement()) {
      if (NodePtr node = parse_node(depth + 1)) field.nodes.push_back(std::move(node));
    }
  }

  VrmlLexer lex_;
  ReadProgress& progress_;
  std::map<std::string, NodePtr, std::less<>> defs_;
};

// --- Placement -----------------------------------------------------------------------------

/// An affine map, row-major 3 x 4: p' = M p + t.
struct Affine {
  std::array<std::array<double, 4>, 3> m{{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}};

  Affine operator*(const Affine& b) const {
    Affine r;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) {
        r.m[i][j] = (j == 3 ? m[i][3] : 0.0);
        for (int k = 0; k < 3; ++k) r.m[i][j] += m[i][k] * b.m[k][j];
      }
    }
    return r;
  }
  std::array<double, 3> apply(double x, double y, double z) const {
    std::array<double, 3> p;
    for (int i = 0; i < 3; ++i) p[i] = m[i][0] * x + m[i][1] * y + m[i][2] * z + m[i][3];
    return p;
  }
  double determinant() const {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
};

Affine translation(double x, double y, double z) {
  Affine a;
  a.m[0][3] = x;
  a.m[1][3] = y;
  a.m[2][3] = z;
  return a;
}

Affine scaling(double x, double y, double z) {
  Affine a;
  a.m[0][0] = x;
  a.m[1][1] = y;
  a.m[2][2] = z;
  return a;
}

/// A turn by `angle` radians about an axis (Rodrigues); a zero axis turns nothing.
Affine rotation(double x, double y, double z, double angle) {
  const double length = std::sqrt(x * x + y * y + z * z);
  Affine a;
  if (length == 0.0 || !std::isfinite(length)) return a;
  x /= length, y /= length, z /= length;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  a.m = {{{t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0},
          {t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0},
          {t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0}}};
  return a;
}

/// A Transform's own map: T C R SR S -SR -C (the order ISO/IEC 14772-1 6.52 gives).
Affine transform_of(const Node& node, const VrmlLexer& lex) {
  auto values = [&](std::string_view name, std::size_t count,
                    std::vector<double> fallback) -> std::vector<double> {
    const Field* f = node.field(name);
    if (!f) return fallback;
    if (f->numbers.values.size() != count) {
      lex.fail(f->line, "Transform's " + std::string(name) + " needs " + std::to_string(count) +
                            " numbers, has " + std::to_string(f->numbers.values.size()));
    }
    return f->numbers.values;
  };
  const auto t = values("translation", 3, {0, 0, 0});
  const auto c = values("center", 3, {0, 0, 0});
  const auto r = values("rotation", 4, {0, 0, 1, 0});
  const auto s = values("scale", 3, {1, 1, 1});
  const auto so = values("scaleOrientation", 4, {0, 0, 1, 0});
  return translation(t[0], t[1], t[2]) * translation(c[0], c[1], c[2]) *
         rotation(r[0], r[1], r[2], r[3]) * rotation(so[0], so[1], so[2], so[3]) *
         scaling(s[0], s[1], s[2]) * rotation(so[0], so[1], so[2], -so[3]) *
         translation(-c[0], -c[1], -c[2]);
}

// --- Meshes --------------------------------------------------------------------------------

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr Color3f kVrmlDefaultDiffuse{0.8f, 0.8f, 0.8f};

/// Appends the scene's faces to one mesh, shape by shape.
class MeshBuilder {
 public:
  MeshBuilder(const VrmlLexer& lex, std::size_t input_bytes, ReadResult& result)
      : lex_(lex), result_(result), budget_(16 * std::uint64_t{input_bytes} + (1u << 20)) {}

  void visit(const Node& node, const Affine& place, int depth) {
    spend(1, node.line);
    if (depth > kMaxDepth) lex_.fail(node.line, "nodes nested too deep (through USE)");
    if (is_group(node.type)) {
      const Affine inner = node.type == "Transform" ? place * transform_of(node, lex_) : place;
      if (const Field* children = node.field("children")) {
        for (const NodePtr& child : children->nodes) visit(*child, inner, depth + 1);
      }
    } else if (node.type == "Shape") {
      shape(node, place);
    }
  }

  bool any_colour() const { return any_colour_; }

 private:
  /// USE can repeat a subtree, and a nest of USEs repeats it exponentially: what one file may
  /// expand to is bounded by its size.
  void spend(std::uint64_t units, std::uint64_t line) {
    if (units > budget_) {
      lex_.fail(line, "the scene repeats its nodes (DEF/USE) far beyond the file's own size");
    }
    budget_ -= units;
  }

  void shape(const Node& node, const Affine& place) {
    const Node* geometry = node.node("geometry");
    if (!geometry) return;
    if (geometry->type != "IndexedFaceSet") {
      // Quoted: a node type skipped whole is whatever bytes the file holds (found by fuzz_wrl).
      lex_.fail(geometry->line, "geometry " + detail::quoted(geometry->type) +
                                    " is not read (only IndexedFaceSet); convert it to a mesh "
                                    "first");
    }
    Color3f diffuse = kVrmlDefaultDiffuse;
    if (const Node* appearance = node.node("appearance")) {
      if (const Node* material = appearance->node("material")) {
        if (const Field* f = material->field("diffuseColor")) {
          const auto& v = f->numbers.values;
          if (v.size() != 3) lex_.fail(f->line, "diffuseColor needs 3 numbers");
          diffuse = colour(v.data(), [&] { return f->line; });
        }
      }
    }
    face_set(*geometry, place, diffuse);
  }

  /// Channels clamped to [0, 1]; `line` is asked only for an error's message.
  template <typename Line>
  Color3f colour(const double* rgb, Line line) const {
    float c[3];
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(rgb[k])) lex_.fail(line(), "colour channel is not a finite number");
      c[k] = static_cast<float>(std::clamp(rgb[k], 0.0, 1.0));
    }
    return {c[0], c[1], c[2]};
  }

  Color3f colour_at(const Numbers& colours, std::size_t i) const {
    return colour(&colours.values[3 * i], [&] { return colours.line_of(3 * i); });
  }

  /// A field's numbers as a list of triples (points, colours).
  const Numbers* triples(const Node* holder, std::string_view name) const {
    if (!holder) return nullptr;
    const Field* f = holder->field(name);
    if (!f) return nullptr;
    if (f->numbers.values.size() % 3 != 0) {
      lex_.fail(f->line, holder->type + "'s " + std::string(name) + " has " +
                             std::to_string(f->numbers.values.size()) +
                             " numbers, not a whole number of triples");
    }
    return &f->numbers;
  }

  /// An index at position k of a list: an integer from -1 to count - 1.
  std::int64_t index_at(const Field& f, std::size_t k, std::size_t count, const char* what) const {
    const double v = f.numbers.values[k];
    if (v != std::floor(v) || v < -1 || v >= static_cast<double>(count)) {
      lex_.fail(f.numbers.line_of(k), std::string(what) + " entry " + std::to_string(k) + " (" +
                                          std::to_string(v) + ") is not -1 or an index below " +
                                          std::to_string(count));
    }
    return static_cast<std::int64_t>(v);
  }

  void face_set(const Node& set, const Affine& place, Color3f diffuse) {
    const Numbers* points = triples(set.node("coord"), "point");
    const Field* coord_index = set.field("coordIndex");
    if (!points || !coord_index) return;
    const Numbers* colours = triples(set.node("color"), "color");
    const Field* colour_index = set.field("colorIndex");
    if (colour_index && colour_index->numbers.values.empty()) colour_index = nullptr;
    const Field* per_vertex_field = set.field("colorPerVertex");
    const bool per_vertex = !per_vertex_field || per_vertex_field->boolean.value_or(true);
    const Field* ccw_field = set.field("ccw");
    const bool flip =
        (ccw_field && !ccw_field->boolean.value_or(true)) != (place.determinant() < 0);
    any_colour_ = any_colour_ || colours;

    const std::size_t point_count = points->values.size() / 3;
    const std::size_t colour_count = colours ? colours->values.size() / 3 : 0;
    const auto base = result_.mesh.positions.size();
    if (base + point_count > kNone) lex_.fail(set.line, "too many vertices to index");
    spend(point_count, set.line);
    // Every point becomes a vertex in file order; a corner coloured otherwise than its point's
    // first corner gets a vertex of its own.
    for (std::size_t i = 0; i < point_count; ++i) {
      const double* p = &points->values[3 * i];
      const auto q = place.apply(p[0], p[1], p[2]);
      for (double v : q) {
        if (!std::isfinite(v) || std::abs(v) > std::numeric_limits<float>::max()) {
          lex_.fail(points->line_of(3 * i),
                    "point " + std::to_string(i) + " is not a finite float where it is placed");
        }
      }
      result_.mesh.positions.emplace_back(static_cast<float>(q[0]), static_cast<float>(q[1]),
                                          static_cast<float>(q[2]));
      const bool own = colours && per_vertex && !colour_index && i < colour_count;
      result_.mesh.colors.push_back(own ? colour_at(*colours, i) : diffuse);
    }
    first_colour_.assign(point_count, kNone);
    split_.clear();

    const auto& indices = coord_index->numbers.values;
    if (colour_index && per_vertex && colour_index->numbers.values.size() < indices.size()) {
      lex_.fail(colour_index->line, "colorIndex has fewer entries than coordIndex");
    }
    std::size_t face = 0;
    for (std::size_t k = 0, start = 0; k <= indices.size(); ++k) {
      if (k < indices.size() && index_at(*coord_index, k, point_count, "coordIndex") >= 0) continue;
      if (k > start) {
        polygon_.clear();
        for (std::size_t j = start; j < k; ++j) {
          const auto point = static_cast<std::uint32_t>(indices[j]);
          polygon_.push_back(corner(
              point, corner_colour(colours, colour_index, per_vertex, j, point, face, colour_count),
              colours, base));
        }
        if (flip) std::reverse(polygon_.begin(), polygon_.end());
        const std::size_t added = append_fan(result_.mesh.triangles, polygon_);
        spend(added, coord_index->line);
        if (added == 0) ++result_.stats.faces_skipped;
        result_.stats.triangles_produced += added;
        ++result_.stats.polygons_read;
        ++face;
      }
      start = k + 1;
    }
  }

  /// The colour index a corner takes (kNone: the shape's diffuse colour).
  std::uint32_t corner_colour(const Numbers* colours, const Field* colour_index, bool per_vertex,
                              std::size_t k, std::uint32_t point, std::size_t face,
                              std::size_t colour_count) const {
    if (!colours) return kNone;
    if (per_vertex) {
      if (!colour_index) {
        if (point >= colour_count) {
          lex_.fail(colours->line_of(0), "Color has " + std::to_string(colour_count) +
                                             " colours, too few for point " +
                                             std::to_string(point));
        }
        return point;
      }
      const auto c = index_at(*colour_index, k, colour_count, "colorIndex");
      if (c < 0) lex_.fail(colour_index->numbers.line_of(k), "colorIndex has -1 at a corner");
      return static_cast<std::uint32_t>(c);
    }
    if (!colour_index) {
      if (face >= colour_count) {
        lex_.fail(colours->line_of(0), "Color has " + std::to_string(colour_count) +
                                           " colours, too few for face " + std::to_string(face));
      }
      return static_cast<std::uint32_t>(face);
    }
    if (face >= colour_index->numbers.values.size()) {
      lex_.fail(colour_index->line, "colorIndex has no entry for face " + std::to_string(face));
    }
    const auto c = index_at(*colour_index, face, colour_count, "colorIndex");
    if (c < 0) lex_.fail(colour_index->numbers.line_of(face), "colorIndex has -1 for a face");
    return static_cast<std::uint32_t>(c);
  }

  /// The vertex for a point with a colour: the point's own, or a copy with that colour.
  std::uint32_t corner(std::uint32_t point, std::uint32_t colour_index, const Numbers* colours,
                       std::size_t base) {
    const auto vertex = static_cast<std::uint32_t>(base + point);
    if (colour_index == kNone) return vertex;
    const Color3f c = colour_at(*colours, colour_index);
    if (first_colour_[point] == kNone) {
      first_colour_[point] = colour_index;
      result_.mesh.colors[vertex] = c;
      return vertex;
    }
    if (first_colour_[point] == colour_index) return vertex;
    const std::uint64_t key = (std::uint64_t{point} << 32) | colour_index;
    const auto [it, added] = split_.try_emplace(key, kNone);
    if (added) {
      if (result_.mesh.positions.size() >= kNone) lex_.fail(1, "too many vertices to index");
      spend(1, colours->line_of(0));
      it->second = static_cast<std::uint32_t>(result_.mesh.positions.size());
      result_.mesh.positions.push_back(result_.mesh.positions[vertex]);
      result_.mesh.colors.push_back(c);
    }
    return it->second;
  }

  const VrmlLexer& lex_;
  ReadResult& result_;
  std::uint64_t budget_;
  bool any_colour_ = false;
  std::vector<std::uint32_t> first_colour_;  // per point of the current set
  std::unordered_map<std::uint64_t, std::uint32_t> split_;
  std::vector<std::uint32_t> polygon_;
};

/// The header line; throws unless it is VRML 2.0 in UTF-8.
void check_header(const ParseInput& input) {
  const std::string_view text = input.text();
  const std::string_view first = text.substr(0, text.find('\n'));
  if (!first.starts_with("#VRML")) fail_at_line(input.name, 1, "no '#VRML V2.0 utf8' header");
  if (first.starts_with("#VRML V1.0")) {
    fail_at_line(input.name, 1, "VRML 1.0 is not read (only VRML 2.0, '#VRML V2.0 utf8')");
  }
  if (!first.starts_with("#VRML V2.0 utf8")) {
    fail_at_line(input.name, 1,
                 "header " + quoted(first) + " is not '#VRML V2.0 utf8' (the only one read)");
  }
}

}  // namespace

bool is_vrml_header(std::string_view head) {
  return head.starts_with("#VRML ");
}

ReadResult read_wrl(const ParseInput& input) {
  check_header(input);
  ReadProgress progress(input.control, input.bytes.size());
  SceneParser parser(input, progress);
  const std::vector<NodePtr> roots = parser.parse();
  ReadResult result{{}, {MeshFormat::wrl}};
  MeshBuilder builder(parser.lexer(), input.bytes.size(), result);
  for (const NodePtr& root : roots) builder.visit(*root, Affine{}, 0);
  if (result.mesh.triangles.empty()) {
    fail_at_line(input.name, 1, "no IndexedFaceSet face with three or more corners");
  }
  if (!builder.any_colour()) result.mesh.colors.clear();
  result.stats.had_colors = result.mesh.has_colors();
  progress.finish();
  return result;
}

MeshHeader probe_wrl(const ParseInput& input) {
  check_header(input);
  return {MeshFormat::wrl, std::nullopt, std::nullopt, false};
}

}  // namespace countershade::detail
