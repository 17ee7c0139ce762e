#include "engine/geometry/vertex_adjacency.h"

#include <algorithm>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/base/errors.h"

namespace countershade {
namespace {

void check_indices(std::size_t vertex_count, std::span<const Triangle> triangles) {
  if (vertex_count > std::numeric_limits<std::uint32_t>::max() / 2 ||
      triangles.size() > std::numeric_limits<std::uint32_t>::max() / 6)
    throw Error("vertex adjacency: mesh too large (" + std::to_string(vertex_count) +
                " vertices, " + std::to_string(triangles.size()) + " triangles)");
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (const std::uint32_t v : triangles[f])
      if (v >= vertex_count)
        throw Error("vertex adjacency: triangle " + std::to_string(f) + " uses vertex " +
                    std::to_string(v) + " of " + std::to_string(vertex_count));
}

/// Insertion sort: buckets hold a handful of entries, where it beats std::sort clearly.
template <typename T>
void sort_small(T* first, T* last) {
  for (T* i = first + 1; i < last; ++i) {
    const T value = *i;
    T* j = i;
    for (; j > first && *(j - 1) > value; --j) *j = *(j - 1);
    *j = value;
  }
}

// Every face edge filed under its smaller vertex as (larger << 1 | runs from larger to
// smaller): bucket v is entries[start[v], start[v + 1]).
struct EdgeBuckets {
  std::vector<std::uint32_t> start;
  std::vector<std::uint64_t> entries;
};

EdgeBuckets file_edges(std::size_t vertex_count, std::span<const Triangle> triangles) {
  EdgeBuckets buckets;
  std::vector<std::uint32_t>& start = buckets.start;
  start.assign(vertex_count + 1, 0);
  for (const Triangle& t : triangles)
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = t[i], b = t[(i + 1) % 3];
      if (a != b) ++start[std::min(a, b) + 1];
    }
  for (std::size_t v = 0; v < vertex_count; ++v) start[v + 1] += start[v];
  buckets.entries.resize(start.back());
  std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
  for (const Triangle& t : triangles)
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = t[i], b = t[(i + 1) % 3];
      if (a == b) continue;
      const std::uint64_t entry = (std::uint64_t{std::max(a, b)} << 1) | (a > b ? 1u : 0u);
      buckets.entries[cursor[std::min(a, b)]++] = entry;
    }
  return buckets;
}

// The distinct neighbours of each bucket after dedupe_buckets: bucket v's first count[v]
// entries, each a larger neighbour w; complex_larger flags, per entry, an edge a halfedge
// structure cannot hold, for w's side.
struct UniqueEdges {
  std::vector<std::uint32_t> count;
  std::vector<std::uint8_t> complex_larger;
};

// Per bucket: sort, count faces and directions per neighbour, keep each neighbour once. Edge
// statistics and the smaller vertex's complex-edge flag go into topology.
UniqueEdges dedupe_buckets(EdgeBuckets& buckets, MeshTopology& topology) {
  const std::size_t vertex_count = buckets.start.size() - 1;
  const std::vector<std::uint32_t>& start = buckets.start;
  std::vector<std::uint64_t>& entries = buckets.entries;
  UniqueEdges unique{std::vector<std::uint32_t>(vertex_count, 0),
                     std::vector<std::uint8_t>(start.back(), 0)};
  struct Counts {
    std::size_t edges = 0, boundary = 0, non_manifold = 0, conflicts = 0;
  };
  constexpr std::size_t chunk = 16384;
  std::vector<Counts> per_chunk((vertex_count + chunk - 1) / chunk);
  tbb::parallel_for(std::size_t{0}, per_chunk.size(), [&](std::size_t c) {
    Counts counts;
    const std::size_t end = std::min(vertex_count, (c + 1) * chunk);
    for (std::size_t v = c * chunk; v < end; ++v) {
      std::uint64_t* first = entries.data() + start[v];
      std::uint64_t* const last = entries.data() + start[v + 1];
      sort_small(first, last);
      std::uint64_t* out = first;
      while (first != last) {
        const std::uint64_t w = *first >> 1;
        std::size_t faces = 0, reversed = 0;
        for (; first != last && (*first >> 1) == w; ++first) ++faces, reversed += *first & 1;
        ++counts.edges;
        if (faces == 1) ++counts.boundary;
        const bool conflict = faces == 2 && reversed != 1;
        if (faces > 2) ++counts.non_manifold;
        if (conflict) ++counts.conflicts;
        if (faces > 2 || conflict) {
          topology.on_complex_edge[v] = 1;
          unique.complex_larger[static_cast<std::size_t>(out - entries.data())] = 1;
        }
        *out++ = w;
      }
      unique.count[v] = static_cast<std::uint32_t>(out - (entries.data() + start[v]));
    }
    per_chunk[c] = counts;
  });
  for (const Counts& c : per_chunk) {
    topology.edges.edges += c.edges;
    topology.edges.boundary_edges += c.boundary;
    topology.edges.non_manifold_edges += c.non_manifold;
    topology.edges.orientation_conflicts += c.conflicts;
  }
  return unique;
}

// Symmetric CSR from the unique edges (v < w), visited in increasing v and w: row w gets
// its smaller neighbours in increasing order before its larger ones, so rows come sorted.
void fill_adjacency(const EdgeBuckets& buckets, const UniqueEdges& unique, MeshTopology& topology) {
  const std::size_t vertex_count = buckets.start.size() - 1;
  const std::vector<std::uint32_t>& start = buckets.start;
  const std::vector<std::uint64_t>& entries = buckets.entries;
  VertexAdjacency& adjacency = topology.adjacency;
  adjacency.offsets.assign(vertex_count + 1, 0);
  for (std::size_t v = 0; v < vertex_count; ++v)
    for (std::uint32_t e = 0; e < unique.count[v]; ++e) {
      ++adjacency.offsets[v + 1];
      ++adjacency.offsets[entries[start[v] + e] + 1];
    }
  for (std::size_t v = 0; v < vertex_count; ++v) adjacency.offsets[v + 1] += adjacency.offsets[v];
  adjacency.neighbors.resize(adjacency.offsets.back());
  std::vector<std::uint32_t> cursor(adjacency.offsets.begin(), adjacency.offsets.end() - 1);
  for (std::size_t v = 0; v < vertex_count; ++v)
    for (std::uint32_t e = 0; e < unique.count[v]; ++e) {
      const auto w = static_cast<std::uint32_t>(entries[start[v] + e]);
      adjacency.neighbors[cursor[v]++] = w;
      adjacency.neighbors[cursor[w]++] = static_cast<std::uint32_t>(v);
      if (unique.complex_larger[start[v] + e]) topology.on_complex_edge[w] = 1;
    }
}

}  // namespace

MeshTopology analyse_topology(std::size_t vertex_count, std::span<const Triangle> triangles) {
  check_indices(vertex_count, triangles);
  EdgeBuckets buckets = file_edges(vertex_count, triangles);
  MeshTopology topology;
  topology.on_complex_edge.assign(vertex_count, 0);
  const UniqueEdges unique = dedupe_buckets(buckets, topology);
  fill_adjacency(buckets, unique, topology);
  return topology;
}

VertexAdjacency build_vertex_adjacency(std::size_t vertex_count,
                                       std::span<const Triangle> triangles) {
  return analyse_topology(vertex_count, triangles).adjacency;
}

EdgeStatistics edge_statistics(std::size_t vertex_count, std::span<const Triangle> triangles) {
  return analyse_topology(vertex_count, triangles).edges;
}

VertexFaces build_vertex_faces(std::size_t vertex_count, std::span<const Triangle> triangles) {
  check_indices(vertex_count, triangles);
  VertexFaces vf;
  vf.offsets.assign(vertex_count + 1, 0);
  // A face goes under each distinct vertex once: count and fill with the same rule.
  auto for_each_corner = [&](auto&& sink) {
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const Triangle& t = triangles[f];
      const auto face = static_cast<std::uint32_t>(f);
      sink(t[0], face);
      if (t[1] != t[0]) sink(t[1], face);
      if (t[2] != t[0] && t[2] != t[1]) sink(t[2], face);
    }
  };
  for_each_corner([&](std::uint32_t v, std::uint32_t) { ++vf.offsets[v + 1]; });
  for (std::size_t v = 0; v < vertex_count; ++v) vf.offsets[v + 1] += vf.offsets[v];
  vf.faces.resize(vf.offsets.back());
  std::vector<std::uint32_t> cursor(vf.offsets.begin(), vf.offsets.end() - 1);
  for_each_corner([&](std::uint32_t v, std::uint32_t f) { vf.faces[cursor[v]++] = f; });
  return vf;
}

Components label_components(const VertexAdjacency& adjacency) {
  const std::size_t n = adjacency.vertex_count();
  constexpr std::uint32_t unseen = ~std::uint32_t{0};
  Components components;
  components.label.assign(n, unseen);
  std::vector<std::uint32_t> stack;
  for (std::size_t start = 0; start < n; ++start) {
    if (components.label[start] != unseen) continue;
    const auto id = static_cast<std::uint32_t>(components.count++);
    components.label[start] = id;
    stack.push_back(static_cast<std::uint32_t>(start));
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      for (const std::uint32_t w : adjacency.neighbors_of(v))
        if (components.label[w] == unseen) {
          components.label[w] = id;
          stack.push_back(w);
        }
    }
  }
  return components;
}

std::size_t connected_components(const VertexAdjacency& adjacency) {
  return label_components(adjacency).count;
}

}  // namespace countershade
