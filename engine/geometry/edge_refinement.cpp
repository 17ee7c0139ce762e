#include "engine/geometry/edge_refinement.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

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

/// The blend sum_k weight_k x blend_k over at most three blends. They lie in one input
/// triangle, so together they name at most three input vertices; should rounding ever give
/// more, the lightest are dropped.
VertexBlend mixed(std::span<const VertexBlend* const> blends, std::span<const float> weights) {
  std::array<std::uint32_t, 9> id{};
  std::array<float, 9> w{};
  std::size_t n = 0;
  for (std::size_t s = 0; s < blends.size(); ++s)
    for (std::size_t k = 0; k < 3; ++k) {
      if (blends[s]->weight[k] == 0.0f || weights[s] == 0.0f) continue;
      std::size_t at = 0;
      while (at < n && id[at] != blends[s]->vertex[k]) ++at;
      if (at == n) {
        id[n] = blends[s]->vertex[k];
        w[n++] = 0.0f;
      }
      w[at] += weights[s] * blends[s]->weight[k];
    }
  while (n > 3) {
    std::size_t lightest = 0;
    for (std::size_t k = 1; k < n; ++k)
      if (w[k] < w[lightest]) lightest = k;
    id[lightest] = id[n - 1];
    w[lightest] = w[--n];
  }
  VertexBlend out;
  float total = 0;
  for (std::size_t k = 0; k < n; ++k) total += w[k];
  for (std::size_t k = 0; k < n; ++k) {
    out.vertex[k] = id[k];
    out.weight[k] = w[k] / total;
  }
  return out;
}

/// Half of a and half of b.
VertexBlend halfway(const VertexBlend& a, const VertexBlend& b) {
  const std::array<const VertexBlend*, 2> blends{&a, &b};
  const std::array<float, 2> weights{0.5f, 0.5f};
  return mixed(blends, weights);
}

/// outer, a blend of inner's vertices, as a blend of the vertices inner's blends name.
VertexBlend combined(const VertexBlend& outer, std::span<const VertexBlend> inner) {
  const std::array<const VertexBlend*, 3> blends{&inner[outer.vertex[0]], &inner[outer.vertex[1]],
                                                 &inner[outer.vertex[2]]};
  return mixed(blends, outer.weight);
}

/// Edge k of a face runs from corner k to corner k + 1.
std::uint64_t face_edge(const Triangle& c, std::size_t k) {
  return edge_key(c[k], c[(k + 1) % 3]);
}

struct LongEdges {
  std::vector<std::uint64_t> keys;  // distinct, sorted
  double longest = 0;               // over all edges
};

/// The edges longer than max_edge, and the longest edge. Parallel and deterministic: each face
/// lists its long edges at its own offset, then one sort.
LongEdges long_edges(const RefinedMesh& m, double max_edge) {
  const auto& tris = m.mesh.triangles;
  const auto& p = m.mesh.positions;
  std::vector<std::uint8_t> count(tris.size());
  LongEdges out;
  out.longest = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, tris.size(), 4096), 0.0,
      [&](const tbb::blocked_range<std::size_t>& r, double top) {
        for (std::size_t t = r.begin(); t < r.end(); ++t) {
          std::uint8_t n = 0;
          for (std::size_t k = 0; k < 3; ++k) {
            const double l = length(p, tris[t][k], tris[t][(k + 1) % 3]);
            top = std::max(top, l);
            n += l > max_edge;
          }
          count[t] = n;
        }
        return top;
      },
      [](double a, double b) { return std::max(a, b); });
  std::vector<std::size_t> offset(tris.size() + 1, 0);
  for (std::size_t t = 0; t < tris.size(); ++t) offset[t + 1] = offset[t] + count[t];
  std::vector<std::uint64_t>& keys = out.keys;
  keys.resize(offset.back());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t t = r.begin(); t < r.end(); ++t) {
                        std::size_t at = offset[t];
                        for (std::size_t k = 0; k < 3 && at < offset[t + 1]; ++k)
                          if (length(p, tris[t][k], tris[t][(k + 1) % 3]) > max_edge)
                            keys[at++] = face_edge(tris[t], k);
                      }
                    });
  tbb::parallel_sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return out;
}

struct FaceOut {
  Triangle corners;
  std::array<TexCoord, 3> uv;
};

/// The faces one face becomes when its edges flagged in `split` are split at the vertices mv:
/// written to out[0..], and how many (1 to 4).
int split_face(const Triangle& c, const std::array<TexCoord, 3>& uv,
               const std::array<bool, 3>& split, const std::array<std::uint32_t, 3>& mv,
               const std::vector<Vec3f>& p, std::array<FaceOut, 4>& out) {
  const int count = split[0] + split[1] + split[2];
  if (count == 0) {
    out[0] = {c, uv};
    return 1;
  }
  std::array<TexCoord, 3> muv{};
  for (std::size_t k = 0; k < 3; ++k)
    if (split[k]) muv[k] = midpoint(uv[k], uv[(k + 1) % 3]);
  if (count == 3) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::size_t prev = (k + 2) % 3;
      out[k] = {{c[k], mv[k], mv[prev]}, {uv[k], muv[k], muv[prev]}};
    }
    out[3] = {{mv[0], mv[1], mv[2]}, {muv[0], muv[1], muv[2]}};
    return 4;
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
  const std::uint32_t m0 = mv[at(0)];
  const TexCoord u0 = muv[at(0)];
  if (count == 1) {
    out[0] = {{a, m0, d}, {ua, u0, ud}};
    out[1] = {{m0, b, d}, {u0, ub, ud}};
    return 2;
  }
  // Edges a-b (m0) and b-d (m1) split: the corner triangle at b, and the quad a m0 m1 d cut
  // along its shorter diagonal.
  const std::uint32_t m1 = mv[at(1)];
  const TexCoord u1 = muv[at(1)];
  out[0] = {{m0, b, m1}, {u0, ub, u1}};
  if (length(p, a, m1) <= length(p, m0, d)) {
    out[1] = {{a, m0, m1}, {ua, u0, u1}};
    out[2] = {{a, m1, d}, {ua, u1, ud}};
  } else {
    out[1] = {{a, m0, d}, {ua, u0, ud}};
    out[2] = {{m0, m1, d}, {u0, u1, ud}};
  }
  return 3;
}

/// One pass: every edge in `keys` (sorted, distinct; the edges longer than the limit) split at
/// its midpoint, in every face. Midpoint i is vertex old_count + i, so the result does not
/// depend on the thread count.
void split_long_edges(RefinedMesh& m, std::span<const std::uint64_t> keys,
                      const RunControl& control) {
  auto& p = m.mesh.positions;
  const std::size_t old_count = p.size();
  p.resize(old_count + keys.size());
  m.blend.resize(old_count + keys.size());
  const std::size_t old_parents = m.parents.size();
  m.parents.resize(old_parents + keys.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, keys.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i) {
                        const auto a = static_cast<std::uint32_t>(keys[i] >> 32);
                        const auto b = static_cast<std::uint32_t>(keys[i] & 0xffffffffu);
                        p[old_count + i] = (p[a] + p[b]) * 0.5f;
                        m.parents[old_parents + i] = {a, b};
                        m.blend[old_count + i] = halfway(m.blend[a], m.blend[b]);
                      }
                    });
  control.checkpoint();
  const auto midpoint_of = [&](std::uint64_t key, std::uint32_t& vertex) {
    const auto it = std::lower_bound(keys.begin(), keys.end(), key);
    if (it == keys.end() || *it != key) return false;
    vertex = static_cast<std::uint32_t>(old_count + static_cast<std::size_t>(it - keys.begin()));
    return true;
  };
  const auto& tris = m.mesh.triangles;
  std::vector<std::size_t> offset(tris.size() + 1, 0);
  std::vector<std::array<std::uint32_t, 3>> mv(tris.size());
  std::vector<std::uint8_t> split_mask(tris.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t t = r.begin(); t < r.end(); ++t) {
                        std::uint8_t mask = 0;
                        for (std::size_t k = 0; k < 3; ++k)
                          if (midpoint_of(face_edge(tris[t], k), mv[t][k]))
                            mask |= static_cast<std::uint8_t>(1u << k);
                        split_mask[t] = mask;
                      }
                    });
  // A face with n split edges becomes n + 1 faces.
  for (std::size_t t = 0; t < tris.size(); ++t)
    offset[t + 1] = offset[t] + 1 + static_cast<std::size_t>(std::popcount(split_mask[t]));
  control.checkpoint();
  std::vector<Triangle> triangles(offset.back());
  std::vector<std::array<TexCoord, 3>> corner_uv(offset.back());
  std::vector<std::uint32_t> face_material(offset.back());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::array<FaceOut, 4> faces{};
                      for (std::size_t t = r.begin(); t < r.end(); ++t) {
                        const std::array<bool, 3> split{(split_mask[t] & 1u) != 0,
                                                        (split_mask[t] & 2u) != 0,
                                                        (split_mask[t] & 4u) != 0};
                        const int n = split_face(tris[t], m.corner_uv[t], split, mv[t], p, faces);
                        for (int k = 0; k < n; ++k) {
                          const std::size_t at = offset[t] + static_cast<std::size_t>(k);
                          triangles[at] = faces[static_cast<std::size_t>(k)].corners;
                          corner_uv[at] = faces[static_cast<std::size_t>(k)].uv;
                          face_material[at] = m.face_material[t];
                        }
                      }
                    });
  m.mesh.triangles = std::move(triangles);
  m.corner_uv = std::move(corner_uv);
  m.face_material = std::move(face_material);
  m.pass_end.push_back(p.size());
}

}  // namespace

RefinedMesh refine_edges(const TriangleMesh& mesh,
                         std::span<const std::array<TexCoord, 3>> corner_uv,
                         std::span<const std::uint32_t> face_material, const RefineOptions& options,
                         const RunControl& control) {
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
    control.checkpoint();
    const LongEdges edges = long_edges(m, options.max_edge);
    m.longest_edge = edges.longest;
    if (edges.keys.empty()) break;
    if (m.mesh.positions.size() + edges.keys.size() > options.max_vertices) {
      m.budget_reached = true;
      break;
    }
    split_long_edges(m, edges.keys, control);
  }
  return m;
}

std::vector<float> interpolate(std::span<const VertexBlend> blend, std::span<const float> field) {
  std::vector<float> out(blend.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blend.size(), 8192),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v < r.end(); ++v) {
                        const VertexBlend& b = blend[v];
                        out[v] = b.weight[0] * field[b.vertex[0]] +
                                 b.weight[1] * field[b.vertex[1]] +
                                 b.weight[2] * field[b.vertex[2]];
                      }
                    });
  return out;
}

std::vector<VertexBlend> compose(std::span<const VertexBlend> outer,
                                 std::span<const VertexBlend> inner) {
  std::vector<VertexBlend> out(outer.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, outer.size(), 8192),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v < r.end(); ++v)
                        out[v] = combined(outer[v], inner);
                    });
  return out;
}

}  // namespace countershade
