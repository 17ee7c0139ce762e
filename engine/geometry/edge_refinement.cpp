#include "engine/geometry/edge_refinement.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "engine/base/errors.h"

namespace countershade {
namespace {

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

double length(const std::vector<Vec3f>& p, std::uint32_t a, std::uint32_t b) {
  return static_cast<double>(norm(p[a] - p[b]));
}

TexCoord midpoint(const TexCoord& a, const TexCoord& b) {
  return {0.5f * (a.u + b.u), 0.5f * (a.v + b.v)};
}

/// Half of a and half of b. Both lie in one input triangle, so together they name at most
/// three input vertices; should rounding ever give a fourth, the lightest is dropped.
VertexBlend halfway(const VertexBlend& a, const VertexBlend& b) {
  std::array<std::uint32_t, 6> id{};
  std::array<float, 6> w{};
  int n = 0;
  for (const VertexBlend* side : {&a, &b})
    for (std::size_t k = 0; k < 3; ++k) {
      if (side->weight[k] == 0.0f) continue;
      int at = 0;
      while (at < n && id[static_cast<std::size_t>(at)] != side->vertex[k]) ++at;
      if (at == n) {
        id[static_cast<std::size_t>(n)] = side->vertex[k];
        w[static_cast<std::size_t>(n++)] = 0.0f;
      }
      w[static_cast<std::size_t>(at)] += 0.5f * side->weight[k];
    }
  while (n > 3) {
    int lightest = 0;
    for (int k = 1; k < n; ++k)
      if (w[static_cast<std::size_t>(k)] < w[static_cast<std::size_t>(lightest)]) lightest = k;
    id[static_cast<std::size_t>(lightest)] = id[static_cast<std::size_t>(n - 1)];
    w[static_cast<std::size_t>(lightest)] = w[static_cast<std::size_t>(--n)];
  }
  VertexBlend out;
  float total = 0;
  for (int k = 0; k < n; ++k) total += w[static_cast<std::size_t>(k)];
  for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
    out.vertex[k] = id[k];
    out.weight[k] = w[k] / total;
  }
  return out;
}

struct Face {
  Triangle corners;
  std::array<TexCoord, 3> uv;
  std::uint32_t material;
};

/// One pass: every edge longer than max_edge split at its midpoint, in every face.
void split_long_edges(RefinedMesh& m, double max_edge) {
  std::unordered_map<std::uint64_t, std::uint32_t> mid;
  auto& p = m.mesh.positions;
  auto midpoint_of = [&](std::uint32_t a, std::uint32_t b) {
    const auto [it, fresh] = mid.try_emplace(edge_key(a, b), static_cast<std::uint32_t>(p.size()));
    if (fresh) {
      p.push_back((p[a] + p[b]) * 0.5f);
      m.blend.push_back(halfway(m.blend[a], m.blend[b]));
    }
    return it->second;
  };
  std::vector<Face> out;
  out.reserve(m.mesh.triangles.size() * 2);
  for (std::size_t t = 0; t < m.mesh.triangles.size(); ++t) {
    const Triangle c = m.mesh.triangles[t];
    const std::array<TexCoord, 3> uv = m.corner_uv[t];
    const std::uint32_t material = m.face_material[t];
    // Edge k runs from corner k to corner k + 1.
    std::array<bool, 3> split{};
    int count = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      split[k] = length(p, c[k], c[(k + 1) % 3]) > max_edge;
      count += split[k];
    }
    if (count == 0) {
      out.push_back({c, uv, material});
      continue;
    }
    std::array<std::uint32_t, 3> mv{};
    std::array<TexCoord, 3> muv{};
    for (std::size_t k = 0; k < 3; ++k)
      if (split[k]) {
        mv[k] = midpoint_of(c[k], c[(k + 1) % 3]);
        muv[k] = midpoint(uv[k], uv[(k + 1) % 3]);
      }
    if (count == 3) {
      for (std::size_t k = 0; k < 3; ++k) {
        const std::size_t prev = (k + 2) % 3;
        out.push_back({{c[k], mv[k], mv[prev]}, {uv[k], muv[k], muv[prev]}, material});
      }
      out.push_back({{mv[0], mv[1], mv[2]}, {muv[0], muv[1], muv[2]}, material});
      continue;
    }
    // Turn the face so that its split edges come first: edge 0 (and edge 1 for two).
    std::size_t r = 0;
    if (count == 1) {
      while (!split[r]) ++r;
    } else {
      while (!(split[r] && split[(r + 1) % 3])) ++r;
    }
    const auto at = [&](std::size_t k) { return (r + k) % 3; };
    const std::uint32_t a = c[at(0)], b = c[at(1)], d = c[at(2)];
    const TexCoord ua = uv[at(0)], ub = uv[at(1)], ud = uv[at(2)];
    if (count == 1) {
      const std::uint32_t m0 = mv[at(0)];
      const TexCoord u0 = muv[at(0)];
      out.push_back({{a, m0, d}, {ua, u0, ud}, material});
      out.push_back({{m0, b, d}, {u0, ub, ud}, material});
      continue;
    }
    // Edges a-b (m0) and b-d (m1) split: the corner triangle at b, and the quad a m0 m1 d cut
    // along its shorter diagonal.
    const std::uint32_t m0 = mv[at(0)], m1 = mv[at(1)];
    const TexCoord u0 = muv[at(0)], u1 = muv[at(1)];
    out.push_back({{m0, b, m1}, {u0, ub, u1}, material});
    if (length(p, a, m1) <= length(p, m0, d)) {
      out.push_back({{a, m0, m1}, {ua, u0, u1}, material});
      out.push_back({{a, m1, d}, {ua, u1, ud}, material});
    } else {
      out.push_back({{a, m0, d}, {ua, u0, ud}, material});
      out.push_back({{m0, m1, d}, {u0, u1, ud}, material});
    }
  }
  m.mesh.triangles.clear();
  m.corner_uv.clear();
  m.face_material.clear();
  for (const Face& f : out) {
    m.mesh.triangles.push_back(f.corners);
    m.corner_uv.push_back(f.uv);
    m.face_material.push_back(f.material);
  }
}

/// The longest edge, and how many distinct edges are longer than max_edge.
std::pair<double, std::size_t> long_edges(const RefinedMesh& m, double max_edge) {
  double longest = 0;
  std::unordered_map<std::uint64_t, bool> seen;
  for (const Triangle& t : m.mesh.triangles)
    for (std::size_t k = 0; k < 3; ++k) {
      const double l = length(m.mesh.positions, t[k], t[(k + 1) % 3]);
      longest = std::max(longest, l);
      if (l > max_edge) seen.emplace(edge_key(t[k], t[(k + 1) % 3]), true);
    }
  return {longest, seen.size()};
}

}  // namespace

RefinedMesh refine_edges(const TriangleMesh& mesh,
                         std::span<const std::array<TexCoord, 3>> corner_uv,
                         std::span<const std::uint32_t> face_material,
                         const RefineOptions& options) {
  if (corner_uv.size() != mesh.triangle_count() || face_material.size() != mesh.triangle_count())
    throw Error("refine_edges: " + std::to_string(corner_uv.size()) + " UV triples and " +
                std::to_string(face_material.size()) + " materials for " +
                std::to_string(mesh.triangle_count()) + " triangles");
  if (!(options.max_edge > 0))
    throw Error("refine_edges: max_edge must be positive, got " + std::to_string(options.max_edge));
  RefinedMesh m;
  m.mesh.positions = mesh.positions;
  m.mesh.triangles = mesh.triangles;
  m.corner_uv.assign(corner_uv.begin(), corner_uv.end());
  m.face_material.assign(face_material.begin(), face_material.end());
  m.blend.resize(mesh.vertex_count());
  for (std::size_t v = 0; v < m.blend.size(); ++v) {
    m.blend[v].vertex[0] = static_cast<std::uint32_t>(v);
    m.blend[v].weight[0] = 1.0f;
  }
  for (;;) {
    const auto [longest, count] = long_edges(m, options.max_edge);
    m.longest_edge = longest;
    if (count == 0) break;
    if (m.mesh.positions.size() + count > options.max_vertices) {
      m.budget_reached = true;
      break;
    }
    split_long_edges(m, options.max_edge);
  }
  return m;
}

std::vector<float> interpolate(std::span<const VertexBlend> blend, std::span<const float> field) {
  std::vector<float> out(blend.size());
  for (std::size_t v = 0; v < blend.size(); ++v) {
    const VertexBlend& b = blend[v];
    out[v] = b.weight[0] * field[b.vertex[0]] + b.weight[1] * field[b.vertex[1]] +
             b.weight[2] * field[b.vertex[2]];
  }
  return out;
}

}  // namespace countershade
