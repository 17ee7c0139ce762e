#pragma once
// A plane-to-plane projective map (a homography), as a photo of a flat plate relates the
// plate's millimetres to the photo's pixels: p' = H p in homogeneous coordinates. Four point
// pairs, no three collinear, fix it (the direct linear transform with h33 = 1).

#include <array>
#include <span>

namespace countershade {

struct Point2 {
  double x = 0, y = 0;
};

class Homography {
 public:
  Homography() = default;  // the identity
  explicit Homography(const std::array<double, 9>& rows) : h_(rows) {}

  /// The map taking from[i] to to[i]. Throws SolverError if the points are degenerate.
  static Homography from_points(std::span<const Point2, 4> from, std::span<const Point2, 4> to);

  Point2 apply(Point2 p) const;
  /// The inverse map. Throws SolverError if this one is singular.
  Homography inverse() const;
  const std::array<double, 9>& rows() const { return h_; }

 private:
  std::array<double, 9> h_{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

}  // namespace countershade
