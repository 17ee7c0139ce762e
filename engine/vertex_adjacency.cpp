#include "engine/vertex_adjacency.h"

#include <algorithm>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/errors.h"

namespace countershade {
namespace {

struct Buckets {
  std::vector<std::uint32_t> offsets, values;
};

/// Buckets (key, value) pairs by key with one counting pass and one filling pass: the CSR
/// layout without a per-vertex container. emit(f, sink) calls sink(key, value) for the pairs
/// of triangle f; it is called twice per triangle, so it must be deterministic.
template <typename Emit>
Buckets bucket_by_vertex(std::size_t vertex_count, std::span<const Triangle> triangles, Emit emit) {
  Buckets buckets;
  buckets.offsets.assign(vertex_count + 1, 0);
  std::uint64_t total = 0;
  for (std::size_t f = 0; f < triangles.size(); ++f)
    emit(f, [&](std::uint32_t key, std::uint32_t) {
      ++buckets.offsets[key + 1];
      ++total;
    });
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw Error("vertex adjacency: mesh too large (" + std::to_string(triangles.size()) +
                " triangles)");
  for (std::size_t v = 0; v < vertex_count; ++v) buckets.offsets[v + 1] += buckets.offsets[v];

  buckets.values.resize(total);
  std::vector<std::uint32_t> cursor(buckets.offsets.begin(), buckets.offsets.end() - 1);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    emit(f, [&](std::uint32_t key, std::uint32_t value) { buckets.values[cursor[key]++] = value; });
  return buckets;
}

void check_indices(std::size_t vertex_count, std::span<const Triangle> triangles) {
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (const std::uint32_t v : triangles[f])
      if (v >= vertex_count)
        throw Error("vertex adjacency: triangle " + std::to_string(f) + " uses vertex " +
                    std::to_string(v) + " of " + std::to_string(vertex_count));
}

}  // namespace

VertexAdjacency build_vertex_adjacency(std::size_t vertex_count,
                                       std::span<const Triangle> triangles) {
  check_indices(vertex_count, triangles);
  // Every directed edge of every triangle, bucketed by its start; duplicates from the two
  // faces of a manifold edge (or many faces of a fin) are removed per vertex below.
  Buckets adjacency = bucket_by_vertex(vertex_count, triangles, [&](std::size_t f, auto&& sink) {
    const Triangle& t = triangles[f];
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = t[i], b = t[(i + 1) % 3];
      if (a == b) continue;
      sink(a, b);
      sink(b, a);
    }
  });

  std::vector<std::uint32_t> unique_count(vertex_count + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_count, 4096), [&](const auto& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      auto first = adjacency.values.begin() + adjacency.offsets[v];
      auto last = adjacency.values.begin() + adjacency.offsets[v + 1];
      std::sort(first, last);
      unique_count[v + 1] = static_cast<std::uint32_t>(std::unique(first, last) - first);
    }
  });
  for (std::size_t v = 0; v < vertex_count; ++v) unique_count[v + 1] += unique_count[v];

  // Compact into a fresh array so the parallel copy never overlaps its source.
  std::vector<std::uint32_t> compact(unique_count.back());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_count, 4096), [&](const auto& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const auto first = adjacency.values.begin() + adjacency.offsets[v];
      std::copy(first, first + (unique_count[v + 1] - unique_count[v]),
                compact.begin() + unique_count[v]);
    }
  });
  VertexAdjacency result;
  result.offsets = std::move(unique_count);
  result.neighbors = std::move(compact);
  return result;
}

VertexFaces build_vertex_faces(std::size_t vertex_count, std::span<const Triangle> triangles) {
  check_indices(vertex_count, triangles);
  Buckets buckets = bucket_by_vertex(vertex_count, triangles, [&](std::size_t f, auto&& sink) {
    const Triangle& t = triangles[f];
    const auto face = static_cast<std::uint32_t>(f);
    sink(t[0], face);
    if (t[1] != t[0]) sink(t[1], face);
    if (t[2] != t[0] && t[2] != t[1]) sink(t[2], face);
  });
  return {std::move(buckets.offsets), std::move(buckets.values)};
}

EdgeStatistics edge_statistics(std::size_t vertex_count, std::span<const Triangle> triangles) {
  check_indices(vertex_count, triangles);
  // Each undirected edge once per face, filed under its smaller vertex; after sorting each
  // bucket the run length of a neighbour is the number of faces on that edge.
  Buckets buckets = bucket_by_vertex(vertex_count, triangles, [&](std::size_t f, auto&& sink) {
    const Triangle& t = triangles[f];
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = t[i], b = t[(i + 1) % 3];
      if (a != b) sink(std::min(a, b), std::max(a, b));
    }
  });

  struct Counts {
    std::size_t edges = 0, boundary = 0, non_manifold = 0;
  };
  std::vector<Counts> per_chunk;
  const std::size_t chunk = 16384;
  per_chunk.resize((vertex_count + chunk - 1) / chunk);
  tbb::parallel_for(std::size_t{0}, per_chunk.size(), [&](std::size_t c) {
    Counts counts;
    const std::size_t end = std::min(vertex_count, (c + 1) * chunk);
    for (std::size_t v = c * chunk; v < end; ++v) {
      auto first = buckets.values.begin() + buckets.offsets[v];
      auto last = buckets.values.begin() + buckets.offsets[v + 1];
      std::sort(first, last);
      while (first != last) {
        const auto run_end = std::upper_bound(first, last, *first);
        const auto faces = run_end - first;
        ++counts.edges;
        if (faces == 1) ++counts.boundary;
        if (faces > 2) ++counts.non_manifold;
        first = run_end;
      }
    }
    per_chunk[c] = counts;
  });

  EdgeStatistics stats;
  for (const Counts& c : per_chunk) {
    stats.edges += c.edges;
    stats.boundary_edges += c.boundary;
    stats.non_manifold_edges += c.non_manifold;
  }
  return stats;
}

std::size_t connected_components(const VertexAdjacency& adjacency) {
  const std::size_t n = adjacency.vertex_count();
  std::vector<bool> seen(n, false);
  std::vector<std::uint32_t> stack;
  std::size_t components = 0;
  for (std::size_t start = 0; start < n; ++start) {
    if (seen[start]) continue;
    ++components;
    seen[start] = true;
    stack.push_back(static_cast<std::uint32_t>(start));
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      for (const std::uint32_t w : adjacency.neighbors_of(v))
        if (!seen[w]) {
          seen[w] = true;
          stack.push_back(w);
        }
    }
  }
  return components;
}

}  // namespace countershade
