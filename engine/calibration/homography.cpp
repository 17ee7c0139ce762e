#include "engine/calibration/homography.h"

#include <cmath>

#include <Eigen/Dense>

#include "engine/base/errors.h"

namespace countershade {

Homography Homography::from_points(std::span<const Point2, 4> from, std::span<const Point2, 4> to) {
  // Each pair gives two rows of A h = b for the eight unknowns h11 .. h32 (h33 = 1).
  Eigen::Matrix<double, 8, 8> a;
  Eigen::Matrix<double, 8, 1> b;
  for (int i = 0; i < 4; ++i) {
    const double x = from[i].x, y = from[i].y, u = to[i].x, v = to[i].y;
    a.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    a.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b(2 * i) = u;
    b(2 * i + 1) = v;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(a);
  if (!lu.isInvertible())
    throw SolverError("homography: the four points are degenerate (three on a line?)");
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  return Homography({h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0});
}

Point2 Homography::apply(Point2 p) const {
  const double w = h_[6] * p.x + h_[7] * p.y + h_[8];
  return {(h_[0] * p.x + h_[1] * p.y + h_[2]) / w, (h_[3] * p.x + h_[4] * p.y + h_[5]) / w};
}

Homography Homography::inverse() const {
  const Eigen::Matrix3d m =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(h_.data());
  const double det = m.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-300)
    throw SolverError("homography: the map is singular");
  const Eigen::Matrix3d inv = m.inverse() / m.inverse()(2, 2);
  std::array<double, 9> rows{};
  for (Eigen::Index r = 0; r < 3; ++r)
    for (Eigen::Index c = 0; c < 3; ++c) rows[static_cast<std::size_t>(3 * r + c)] = inv(r, c);
  return Homography(rows);
}

}  // namespace countershade
