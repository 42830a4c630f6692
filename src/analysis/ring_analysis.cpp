#include "analysis/ring_analysis.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace cntdem {

RingAnalysis analyze_ring(const std::vector<double>& x, int first, int count, double spacing,
                          const std::vector<int>& contacts) {
  RingAnalysis r;
  Eigen::MatrixXd P(count, 3);
  for (int i = 0; i < count; ++i)
    for (int c = 0; c < 3; ++c) P(i, c) = x[3 * (first + i) + c];
  const Eigen::RowVector3d mean = P.colwise().mean();
  const Eigen::MatrixXd C = P.rowwise() - mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C.transpose() * C);
  const Eigen::Vector3d normal = es.eigenvectors().col(0);  // smallest spread
  const Eigen::Vector3d e1 = es.eigenvectors().col(2), e2 = normal.cross(e1);
  Eigen::VectorXd u = C * e1, v = C * e2, h = C * normal;
  r.out_of_plane_rms = std::sqrt(h.squaredNorm() / count);

  // Algebraic (Kasa) fit as the start, refined by Gauss-Newton on the
  // geometric distances (the algebraic fit is biased for partial arcs).
  Eigen::MatrixXd A(count, 3);
  Eigen::VectorXd b(count);
  for (int i = 0; i < count; ++i) {
    A(i, 0) = u[i];
    A(i, 1) = v[i];
    A(i, 2) = 1.0;
    b[i] = -(u[i] * u[i] + v[i] * v[i]);
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  double cu = -0.5 * s[0], cv = -0.5 * s[1];
  double R = std::sqrt(std::max(0.0, cu * cu + cv * cv - s[2]));
  for (int it = 0; it < 20; ++it) {
    Eigen::MatrixXd J(count, 3);
    Eigen::VectorXd res(count);
    for (int i = 0; i < count; ++i) {
      const double du = u[i] - cu, dv = v[i] - cv, d = std::hypot(du, dv);
      res[i] = d - R;
      J(i, 0) = -du / d;
      J(i, 1) = -dv / d;
      J(i, 2) = -1.0;
    }
    const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-res);
    cu += step[0];
    cv += step[1];
    R += step[2];
    if (step.norm() < 1e-12 * (1 + R)) break;
  }
  double ss = 0;
  for (int i = 0; i < count; ++i) ss += std::pow(std::hypot(u[i] - cu, v[i] - cv) - R, 2);
  r.fit_rms = std::sqrt(ss / count);
  r.radius = R;
  r.curvature = R > 0 ? 1.0 / R : 0.0;

  // polar angle swept along the chain, unwrapped
  double total = 0, prev = std::atan2(v[0] - cv, u[0] - cu);
  for (int i = 1; i < count; ++i) {
    const double a = std::atan2(v[i] - cv, u[i] - cu);
    double d = a - prev;
    while (d > M_PI) d -= 2 * M_PI;
    while (d < -M_PI) d += 2 * M_PI;
    total += d;
    prev = a;
  }
  r.turning_angle = std::fabs(total);
  r.overlap_length = (r.turning_angle - 2 * M_PI) * R;

  for (int i = 1; i + 1 < count; ++i) {
    const Eigen::Vector3d a = (P.row(i) - P.row(i - 1)).transpose(), c = (P.row(i + 1) - P.row(i)).transpose();
    const double ang = std::atan2(a.cross(c).norm(), a.dot(c));
    r.max_local_curvature = std::max(r.max_local_curvature, ang / spacing);
  }
  if (!contacts.empty())
    for (int i = 0; i < count; ++i)
      if (contacts[first + i] > 0) ++r.elements_in_contact;
  r.contact_overlap_length = 0.5 * r.elements_in_contact * spacing;
  r.closed = r.turning_angle > 2 * M_PI && r.elements_in_contact > 0;
  return r;
}

double mean_pair_spacing(const std::vector<double>& x, int first_a, int count_a, int first_b, int count_b) {
  double sum = 0;
  int n = 0;
  for (int i = first_a + count_a / 4; i < first_a + count_a - count_a / 4; ++i) {
    double best = std::numeric_limits<double>::max();
    for (int j = first_b; j < first_b + count_b; ++j) {
      const double d =
          std::hypot(std::hypot(x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1]), x[3 * i + 2] - x[3 * j + 2]);
      best = std::min(best, d);
    }
    sum += best;
    ++n;
  }
  return n ? sum / n : 0.0;
}

}  // namespace cntdem
