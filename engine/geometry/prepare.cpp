#include "engine/geometry/prepare.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "engine/base/errors.h"
#include "engine/base/thread_budget.h"
#include "engine/geometry/vertex_normals.h"

namespace countershade {
namespace {

enum class FaceFault : std::uint8_t { none, repeated_index, non_finite, zero_area, duplicate };

FaceFault classify(const TriangleMesh& mesh, const Triangle& t) {
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return FaceFault::repeated_index;
  const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
  if (!is_finite(a) || !is_finite(b) || !is_finite(c)) return FaceFault::non_finite;
  // Exactly zero only: slivers carry shape, and the cotangent weights clamp them later.
  const Vec3d n = cross(b - a, c - a);
  if (n.x == 0.0 && n.y == 0.0 && n.z == 0.0) return FaceFault::zero_area;
  return FaceFault::none;
}

/// Marks every face whose vertex set equals an earlier face's (in either winding). Faces are
/// bucketed by their smallest vertex, so only the few faces around one vertex are compared.
void mark_duplicates(const TriangleMesh& mesh, std::vector<FaceFault>& faults) {
  // Each face's vertices in increasing order, and the faces filed under their smallest
  // vertex only (a face with one vertex thrice is listed once).
  std::vector<Triangle> sorted(mesh.triangle_count()), key_only(mesh.triangle_count());
  for (std::size_t f = 0; f < mesh.triangle_count(); ++f) {
    Triangle t = mesh.triangles[f];
    std::sort(t.begin(), t.end());
    sorted[f] = t;
    key_only[f] = {t[0], t[0], t[0]};
  }
  const VertexFaces by_min = build_vertex_faces(mesh.vertex_count(), key_only);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, mesh.vertex_count(), 4096), [&](const auto& range) {
        std::vector<std::uint32_t> bucket;
        for (std::size_t v = range.begin(); v != range.end(); ++v) {
          bucket.clear();
          for (const std::uint32_t f : by_min.faces_of(static_cast<std::uint32_t>(v)))
            if (faults[f] == FaceFault::none) bucket.push_back(f);
          if (bucket.size() < 2) continue;
          // Stable by face index, so the first occurrence is the one kept.
          std::stable_sort(bucket.begin(), bucket.end(),
                           [&](std::uint32_t x, std::uint32_t y) { return sorted[x] < sorted[y]; });
          for (std::size_t i = 1; i < bucket.size(); ++i)
            if (sorted[bucket[i]] == sorted[bucket[i - 1]])
              faults[bucket[i]] = FaceFault::duplicate;
        }
      });
}

/// Flags the vertices whose faces form more than one fan (a bow-tie or a pinch): the links
/// of their faces -- the edges opposite them -- do not join into one path or cycle.
void mark_split_fans(const TriangleMesh& mesh, const VertexFaces& around,
                     std::vector<std::uint8_t>& flagged) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertex_count(), 4096),
                    [&](const auto& range) {
                      std::vector<std::uint32_t> link, parent;
                      for (std::size_t v = range.begin(); v != range.end(); ++v) {
                        if (flagged[v]) continue;
                        link.clear();
                        parent.clear();
                        auto local = [&](std::uint32_t w) {
                          const auto it = std::find(link.begin(), link.end(), w);
                          if (it != link.end())
                            return static_cast<std::uint32_t>(it - link.begin());
                          link.push_back(w);
                          parent.push_back(static_cast<std::uint32_t>(parent.size()));
                          return static_cast<std::uint32_t>(link.size() - 1);
                        };
                        auto root = [&](std::uint32_t x) {
                          while (parent[x] != x) x = parent[x] = parent[parent[x]];
                          return x;
                        };
                        const auto vertex = static_cast<std::uint32_t>(v);
                        for (const std::uint32_t f : around.faces_of(vertex)) {
                          const Triangle& t = mesh.triangles[f];
                          const int k = t[0] == vertex ? 0 : (t[1] == vertex ? 1 : 2);
                          const std::uint32_t a = local(t[(k + 1) % 3]), b = local(t[(k + 2) % 3]);
                          parent[root(a)] = root(b);
                        }
                        std::size_t roots = 0;
                        for (std::uint32_t i = 0; i < parent.size(); ++i) roots += root(i) == i;
                        if (roots > 1) flagged[v] = 1;
                      }
                    });
}

using HalfedgeMesh = OpenMesh::TriMesh_ArrayKernelT<>;

/// Whether OpenMesh's add_face would accept the triangle, by its own three tests in its own
/// order, so that refusals are counted without it printing a line for each: every vertex
/// must still be on a boundary (else "complex vertex"); no halfedge of the face may have a
/// face already (else "complex edge": a third face on an edge, or a flipped neighbour); and
/// where two consecutive halfedges exist but are not linked, the fan between them must have
/// another boundary gap to move into (else "patch re-linking failed").
bool halfedge_mesh_accepts(const HalfedgeMesh& he, const OpenMesh::VertexHandle (&v)[3]) {
  OpenMesh::HalfedgeHandle h[3];
  for (int i = 0; i < 3; ++i)
    if (!he.is_boundary(v[i])) return false;
  for (int i = 0; i < 3; ++i) {
    h[i] = he.find_halfedge(v[i], v[(i + 1) % 3]);
    if (h[i].is_valid() && !he.is_boundary(h[i])) return false;
  }
  for (int i = 0; i < 3; ++i) {
    const OpenMesh::HalfedgeHandle inner_prev = h[i], inner_next = h[(i + 1) % 3];
    if (!inner_prev.is_valid() || !inner_next.is_valid()) continue;
    if (he.next_halfedge_handle(inner_prev) == inner_next) continue;
    OpenMesh::HalfedgeHandle gap = he.opposite_halfedge_handle(inner_next);
    do gap = he.opposite_halfedge_handle(he.next_halfedge_handle(gap));
    while (!he.is_boundary(gap));
    if (gap == inner_prev) return false;
  }
  return true;
}

/// Faces a halfedge structure refuses, counted by building an OpenMesh TriMesh of the given
/// faces in order (each vertex added when a face first uses it).
std::size_t count_halfedge_refusals(const TriangleMesh& mesh, std::span<const std::uint32_t> faces,
                                    const RunControl& control) {
  constexpr int none = -1;
  std::vector<int> handle(mesh.vertex_count(), none);
  HalfedgeMesh he;
  he.reserve(std::min(mesh.vertex_count(), 3 * faces.size()), 3 * faces.size() / 2 + 3,
             faces.size());
  auto vertex = [&](std::uint32_t v) {
    if (handle[v] == none) {
      const Vec3f& p = mesh.positions[v];
      handle[v] = he.add_vertex(HalfedgeMesh::Point(p.x, p.y, p.z)).idx();
    }
    return OpenMesh::VertexHandle(handle[v]);
  };

  std::size_t refused = 0;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (i % 65536 == 0) control.checkpoint();
    const Triangle& t = mesh.triangles[faces[i]];
    const OpenMesh::VertexHandle v[3] = {vertex(t[0]), vertex(t[1]), vertex(t[2])};
    if (!halfedge_mesh_accepts(he, v) || !he.add_face(v[0], v[1], v[2]).is_valid()) ++refused;
  }
  return refused;
}

std::string removal_summary(const PrepareReport& r, std::size_t repeated, std::size_t non_finite,
                            std::size_t zero_area) {
  return "no valid face left of " + std::to_string(r.input_triangles) + " (" +
         std::to_string(repeated) + " with a repeated vertex, " + std::to_string(non_finite) +
         " with non-finite coordinates, " + std::to_string(zero_area) + " of zero area, " +
         std::to_string(r.duplicate_faces_removed) + " duplicates)";
}

void check_indices(const TriangleMesh& mesh) {
  if (mesh.has_colors() && mesh.colors.size() != mesh.vertex_count())
    throw Error("prepare: " + std::to_string(mesh.colors.size()) + " colours for " +
                std::to_string(mesh.vertex_count()) + " vertices");
  for (std::size_t f = 0; f < mesh.triangle_count(); ++f)
    for (const std::uint32_t v : mesh.triangles[f])
      if (v >= mesh.vertex_count())
        throw Error("prepare: face " + std::to_string(f) + " uses vertex " + std::to_string(v) +
                    " but there are " + std::to_string(mesh.vertex_count()));
}

// What is wrong with each face, counted by kind for the report and its messages.
struct FaceFaults {
  std::vector<FaceFault> of_face;
  std::size_t repeated = 0, non_finite = 0, zero_area = 0;
};

FaceFaults find_face_faults(const TriangleMesh& mesh, PrepareReport& report) {
  FaceFaults faults;
  faults.of_face.resize(mesh.triangle_count());
  std::vector<FaceFault>& of_face = faults.of_face;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, of_face.size(), 8192), [&](const auto& r) {
    for (std::size_t f = r.begin(); f != r.end(); ++f)
      of_face[f] = classify(mesh, mesh.triangles[f]);
  });
  mark_duplicates(mesh, of_face);
  for (const FaceFault fault : of_face) {
    faults.repeated += fault == FaceFault::repeated_index;
    faults.non_finite += fault == FaceFault::non_finite;
    faults.zero_area += fault == FaceFault::zero_area;
    report.duplicate_faces_removed += fault == FaceFault::duplicate;
  }
  report.degenerate_faces_removed = faults.repeated + faults.non_finite + faults.zero_area;
  return faults;
}

// The faces without fault and the vertices they use, into out.mesh and out.source_vertex.
// Kept vertices stay in input order, so every per-vertex result maps back onto the scan.
void keep_valid_faces(const TriangleMesh& mesh, const FaceFaults& faults, PreparedMesh& out) {
  PrepareReport& report = out.report;
  constexpr std::uint32_t unused = ~std::uint32_t{0};
  std::vector<std::uint32_t> new_index(mesh.vertex_count(), unused);
  for (std::size_t f = 0; f < mesh.triangle_count(); ++f)
    if (faults.of_face[f] == FaceFault::none)
      for (const std::uint32_t v : mesh.triangles[f]) new_index[v] = 0;
  TriangleMesh& clean = out.mesh;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (new_index[v] == unused) continue;
    new_index[v] = static_cast<std::uint32_t>(out.source_vertex.size());
    out.source_vertex.push_back(static_cast<std::uint32_t>(v));
  }
  report.unreferenced_vertices_removed = mesh.vertex_count() - out.source_vertex.size();
  if (out.source_vertex.empty())
    throw InvalidMeshError("prepare: " + removal_summary(report, faults.repeated, faults.non_finite,
                                                         faults.zero_area));

  clean.positions.reserve(out.source_vertex.size());
  for (const std::uint32_t v : out.source_vertex) clean.positions.push_back(mesh.positions[v]);
  if (mesh.has_colors()) {
    clean.colors.reserve(out.source_vertex.size());
    for (const std::uint32_t v : out.source_vertex) clean.colors.push_back(mesh.colors[v]);
  }
  clean.triangles.reserve(mesh.triangle_count() - report.degenerate_faces_removed -
                          report.duplicate_faces_removed);
  for (std::size_t f = 0; f < mesh.triangle_count(); ++f) {
    if (faults.of_face[f] != FaceFault::none) continue;
    const Triangle& t = mesh.triangles[f];
    clean.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  }
}

// The halfedge check, on the components that are not plainly an oriented manifold: those with
// a complex edge or a vertex whose faces form more than one fan.
std::size_t count_non_manifold_faces(const TriangleMesh& clean, const VertexFaces& around,
                                     const Components& components,
                                     std::vector<std::uint8_t>& suspicious,
                                     const RunControl& control) {
  mark_split_fans(clean, around, suspicious);
  std::vector<std::uint8_t> checked_component(components.count, 0);
  for (std::size_t v = 0; v < clean.vertex_count(); ++v)
    if (suspicious[v]) checked_component[components.label[v]] = 1;
  std::vector<std::uint32_t> checked_faces;
  for (std::size_t f = 0; f < clean.triangle_count(); ++f)
    if (checked_component[components.label[clean.triangles[f][0]]])
      checked_faces.push_back(static_cast<std::uint32_t>(f));
  return count_halfedge_refusals(clean, checked_faces, control);
}

PreparedMesh prepare_in_arena(TriangleMesh mesh, const RunControl& control,
                              NormalWeighting weighting) {
  StageProgress progress(control, Stage::prepare, 4);
  PreparedMesh out;
  PrepareReport& report = out.report;
  report.input_vertices = mesh.vertex_count();
  report.input_triangles = mesh.triangle_count();
  check_indices(mesh);
  const FaceFaults faults = find_face_faults(mesh, report);
  progress.advance(1);

  keep_valid_faces(mesh, faults, out);
  mesh = TriangleMesh{};  // the input copy is no longer needed; give its memory back early
  progress.advance(1);

  const TriangleMesh& clean = out.mesh;
  const VertexFaces around = build_vertex_faces(clean.vertex_count(), clean.triangles);
  out.normals = vertex_normals(clean, around, weighting);
  MeshTopology topology = analyse_topology(clean.vertex_count(), clean.triangles);
  out.adjacency = std::move(topology.adjacency);
  report.boundary_edges = topology.edges.boundary_edges;
  report.non_manifold_edges = topology.edges.non_manifold_edges;
  progress.advance(1);

  const Components components = label_components(out.adjacency);
  report.connected_components = components.count;
  report.non_manifold_faces =
      count_non_manifold_faces(clean, around, components, topology.on_complex_edge, control);
  progress.advance(1);
  progress.finish();
  return out;
}

}  // namespace

PreparedMesh prepare_mesh(TriangleMesh mesh, const RunControl& control, NormalWeighting weighting) {
  return with_thread_budget(control.threads,
                            [&] { return prepare_in_arena(std::move(mesh), control, weighting); });
}

}  // namespace countershade
