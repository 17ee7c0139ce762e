#include "support/triangle_distance.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace countershade::testing {
namespace {

double clamp01(double t) {
  return std::clamp(t, 0.0, 1.0);
}

// The point of triangle abc closest to p (Ericson, Real-Time Collision Detection, 5.1.5:
// the Voronoi regions of the vertices, then of the edges, then the face).
Vec3d closest_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3d cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denominator = va + vb + vc;
  if (denominator <= 0) return a;  // a degenerate triangle: its vertices and edges decide
  return a + ab * (vb / denominator) + ac * (vc / denominator);
}

// The least distance between segments p1q1 and p2q2 (Ericson 5.1.9).
double segment_distance(const Vec3d& p1, const Vec3d& q1, const Vec3d& p2, const Vec3d& q2) {
  const Vec3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r);
  constexpr double kTiny = 1e-18;
  double s = 0, t = 0;
  if (a <= kTiny && e <= kTiny) return norm(r);
  if (a <= kTiny) {
    t = clamp01(f / e);
  } else {
    const double c = dot(d1, r);
    if (e <= kTiny) {
      s = clamp01(-c / a);
    } else {
      const double b = dot(d1, d2), denominator = a * e - b * b;
      s = denominator > kTiny ? clamp01((b * f - c * e) / denominator) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = clamp01(-c / a);
      } else if (t > 1) {
        t = 1;
        s = clamp01((b - c) / a);
      }
    }
  }
  return norm((p1 + d1 * s) - (p2 + d2 * t));
}

// Whether segment pq crosses or touches triangle abc (the plane's crossing inside the triangle).
bool segment_hits_triangle(const Vec3d& p, const Vec3d& q, const TriangleCorners& t) {
  const Vec3d n = cross(t[1] - t[0], t[2] - t[0]);
  const double dp = dot(n, p - t[0]), dq = dot(n, q - t[0]);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq) return false;
  const Vec3d x = p + (q - p) * (dp / (dp - dq));
  for (int i = 0; i < 3; ++i) {
    if (dot(n, cross(t[(i + 1) % 3] - t[i], x - t[i])) < 0) return false;
  }
  return true;
}

}  // namespace

double box_distance(const Vec3d& a_lo, const Vec3d& a_hi, const Vec3d& b_lo, const Vec3d& b_hi) {
  double sum = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double d = std::max({0.0, a_lo[axis] - b_hi[axis], b_lo[axis] - a_hi[axis]});
    sum += d * d;
  }
  return std::sqrt(sum);
}

double triangle_distance(const TriangleCorners& a, const TriangleCorners& b) {
  // Two triangles that do not meet are closest at a vertex of one against the other, or at
  // a pair of edges; when they meet, an edge of one crosses the other.
  for (int i = 0; i < 3; ++i) {
    if (segment_hits_triangle(a[i], a[(i + 1) % 3], b)) return 0;
    if (segment_hits_triangle(b[i], b[(i + 1) % 3], a)) return 0;
  }
  double best = INFINITY;
  for (int i = 0; i < 3; ++i) {
    best = std::min(best, norm(a[i] - closest_on_triangle(a[i], b[0], b[1], b[2])));
    best = std::min(best, norm(b[i] - closest_on_triangle(b[i], a[0], a[1], a[2])));
    for (int j = 0; j < 3; ++j) {
      best = std::min(best, segment_distance(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]));
    }
  }
  return best;
}

namespace {

// A bounding-box tree over a mesh's triangles, for the search of near pairs: leaves of at
// most 8 triangles, split at the median of the longest axis of their centres.
struct BoxTree {
  struct Node {
    Vec3d lo, hi;
    std::size_t begin = 0, end = 0;  // triangles [begin, end) of `order`
    int left = -1, right = -1;       // children; -1 for a leaf
  };
  std::vector<TriangleCorners> triangles;
  std::vector<std::size_t> order;
  std::vector<Node> nodes;

  explicit BoxTree(const TriangleMesh& mesh) {
    for (const Triangle& t : mesh.triangles) {
      triangles.push_back(
          {Vec3d(mesh.positions[t[0]]), Vec3d(mesh.positions[t[1]]), Vec3d(mesh.positions[t[2]])});
    }
    order.resize(triangles.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    if (!order.empty()) build(0, order.size());
  }

  int build(std::size_t begin, std::size_t end) {
    Node node;
    node.begin = begin;
    node.end = end;
    node.lo = Vec3d{INFINITY, INFINITY, INFINITY};
    node.hi = -node.lo;
    for (std::size_t k = begin; k < end; ++k) {
      for (const Vec3d& p : triangles[order[k]]) {
        for (int a = 0; a < 3; ++a) {
          node.lo[a] = std::min(node.lo[a], p[a]);
          node.hi[a] = std::max(node.hi[a], p[a]);
        }
      }
    }
    const int index = static_cast<int>(nodes.size());
    nodes.push_back(node);
    if (end - begin > 8) {
      const Vec3d extent = node.hi - node.lo;
      const int axis = extent[0] >= extent[1] && extent[0] >= extent[2] ? 0
                       : extent[1] >= extent[2]                         ? 1
                                                                        : 2;
      const std::size_t mid = (begin + end) / 2;
      auto centre = [&](std::size_t t) {
        const auto& c = triangles[t];
        return c[0][axis] + c[1][axis] + c[2][axis];
      };
      std::nth_element(order.begin() + static_cast<std::ptrdiff_t>(begin),
                       order.begin() + static_cast<std::ptrdiff_t>(mid),
                       order.begin() + static_cast<std::ptrdiff_t>(end),
                       [&](std::size_t x, std::size_t y) { return centre(x) < centre(y); });
      const int left = build(begin, mid);
      const int right = build(mid, end);
      nodes[index].left = left;
      nodes[index].right = right;
    }
    return index;
  }
};

// Both trees at once: a pair of nodes is opened only while their boxes are nearer than the
// best distance found so far.
void nearest(const BoxTree& ta, int na, const BoxTree& tb, int nb, double& best) {
  const auto& a = ta.nodes[na];
  const auto& b = tb.nodes[nb];
  if (box_distance(a.lo, a.hi, b.lo, b.hi) >= best) return;
  const bool a_leaf = a.left < 0, b_leaf = b.left < 0;
  if (a_leaf && b_leaf) {
    for (std::size_t i = a.begin; i < a.end; ++i)
      for (std::size_t j = b.begin; j < b.end; ++j)
        best =
            std::min(best, triangle_distance(ta.triangles[ta.order[i]], tb.triangles[tb.order[j]]));
    return;
  }
  const Vec3d ea = a.hi - a.lo, eb = b.hi - b.lo;
  if (b_leaf || (!a_leaf && norm(ea) >= norm(eb))) {
    nearest(ta, a.left, tb, nb, best);
    nearest(ta, a.right, tb, nb, best);
  } else {
    nearest(ta, na, tb, b.left, best);
    nearest(ta, na, tb, b.right, best);
  }
}

}  // namespace

double mesh_distance_up_to(const TriangleMesh& a, const TriangleMesh& b, double limit) {
  const BoxTree ta(a), tb(b);
  double best = limit;
  if (!ta.nodes.empty() && !tb.nodes.empty()) nearest(ta, 0, tb, 0, best);
  return best;
}

}  // namespace countershade::testing
