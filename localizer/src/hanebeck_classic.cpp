#include "glint/localizer/hanebeck_classic.h"

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace glint::localizer {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd gainMatrix(const MatrixXd& H, const MatrixXd& W) {
  const MatrixXd HtW = H.transpose() * W;
  return (HtW * H).ldlt().solve(HtW);
}

// Positive root of a r^2 + b r + c = 0 closest to `prefer` (the paper leaves the choice of
// two positive roots to additional information; we take the one that fits best).
double positiveRoot(double a, double b, double c, const std::function<double(double)>& misfit) {
  std::vector<double> roots;
  if (std::abs(a) < 1e-300) {
    if (b != 0) roots.push_back(-c / b);
  } else {
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      roots.push_back(q / a);
      if (q != 0) roots.push_back(c / q);
    } else {
      roots.push_back(-b / (2 * a));  // the nearest real point of a noisy, slightly negative discriminant
    }
  }
  double best = std::nan(""), bestM = std::numeric_limits<double>::infinity();
  for (double r : roots)
    if (r > 0 && misfit(r) < bestM) bestM = misfit(r), best = r;
  return best;
}

// The final stage shared by point and plane: psi from e with E^-1 (weighted) or as given,
// d = 1 - e^T E^-1 e, S_psi = d (H^T E^-1 H)^-1, all through the whitened rows L^-1 D^-1.
HanebeckClassicResult finishWhitened(const MatrixXd& H, const VectorXd& b, const MatrixXd& S, const MatrixXd& Dinv,
                                     bool weighted, VectorXd psi, double r) {
  HanebeckClassicResult out;
  const Eigen::LLT<MatrixXd> llt(S);
  const MatrixXd Wh = llt.matrixL().solve(Dinv);
  const MatrixXd A = Wh * H;
  const VectorXd y = Wh * b;
  if (weighted) psi = A.colPivHouseholderQr().solve(y);
  const VectorXd e = y - A * psi;
  out.d = 1.0 - e.squaredNorm();
  out.psi = psi;
  out.r = r;
  out.Spsi = out.d * (A.transpose() * A).inverse();
  out.ok = psi.allFinite() && out.Spsi.allFinite();
  return out;
}

}  // namespace

HanebeckClassicResult hanebeckPoint(const MatrixXd& C, const VectorXd& R, const MatrixXd& S, bool weighted) {
  HanebeckClassicResult out;
  const auto n = C.rows();
  const MatrixXd H = 2 * C;
  VectorXd delta(n);
  for (Eigen::Index i = 0; i < n; ++i) delta(i) = C.row(i).squaredNorm() - R(i) * R(i);
  const MatrixXd RD = R.asDiagonal();
  const MatrixXd I = MatrixXd::Identity(n, n);

  auto solveR = [&](const MatrixXd& W, VectorXd& alpha, VectorXd& beta, MatrixXd& G) {
    G = gainMatrix(H, W);
    alpha = G * delta;
    beta = G * R;
    auto misfit = [&](double r) {
      const VectorXd e = delta + 2 * r * R - H * (alpha + 2 * r * beta);
      return (e.transpose() * W * e)(0);
    };
    return positiveRoot(4 * beta.squaredNorm() - 1, 4 * alpha.dot(beta), alpha.squaredNorm(), misfit);
  };

  VectorXd alpha, beta;
  MatrixXd G;
  MatrixXd W = weighted ? MatrixXd((RD * S * RD).inverse()) : I;
  double r = solveR(W, alpha, beta, G);
  if (!(r > 0)) {
    out.note = "no positive root of eq. 7";
    return out;
  }
  double rWeights = r;
  if (weighted) {
    W = (4 * (r * I - RD) * S * (r * I - RD)).inverse();
    const double r2 = solveR(W, alpha, beta, G);
    if (r2 > 0) r = r2;
  }
  const VectorXd b = delta + 2 * r * R;
  VectorXd psi = G * b;  // = alpha + 2 r beta, with W approximating E^-1
  // E = D S D^T from the estimates (eq. 11-13 with the derived factor). E is ill-conditioned
  // for a distant reflector, so it is never inverted: D^-1 follows from Sherman-Morrison,
  // D^-1 = (1/2) (r I - R_D)^-1 {I + R eta^T G}, eta = gamma / (1 - gamma^T beta) (eq. 20-21),
  // and E^-1 = D^-T S^-1 D^-1 enters through the whitened rows L^-1 D^-1 (S = L L^T).
  const double den = 2 * psi.dot(beta) - r;
  const VectorXd gamma = 2 * psi / den;
  const VectorXd eta = gamma / (1 - gamma.dot(beta));
  const MatrixXd Dinv = 0.5 * (r * I - RD).inverse() * (I + R * eta.transpose() * G);
  HanebeckClassicResult res = finishWhitened(H, b, S, Dinv, weighted, psi, r);
  res.rWeights = rWeights;
  return res;
}

HanebeckClassicResult hanebeckPlane(const MatrixXd& C, const VectorXd& R, const MatrixXd& S, bool weighted) {
  HanebeckClassicResult out;
  const auto n = C.rows();
  const MatrixXd H = 4 * C;
  VectorXd delta(n);
  for (Eigen::Index i = 0; i < n; ++i) delta(i) = C.row(i).squaredNorm() - R(i) * R(i);
  const MatrixXd RD = R.asDiagonal();
  const MatrixXd I = MatrixXd::Identity(n, n);
  const VectorXd one = VectorXd::Ones(n);
  MatrixXd W = weighted ? MatrixXd((RD * S * RD).inverse()) : I;
  MatrixXd G = gainMatrix(H, W);
  VectorXd alpha = G * delta, beta = G * one;
  // Both roots satisfy |psi|^2 = s; the residual of the over-determined rows tells them apart.
  auto misfit = [&](double s) {
    const VectorXd e = delta + 4 * s * one - H * (alpha + 4 * s * beta);
    return (e.transpose() * W * e)(0);
  };
  const double s = positiveRoot(16 * beta.squaredNorm(), 8 * alpha.dot(beta) - 1, alpha.squaredNorm(), misfit);
  if (!(s > 0)) {
    out.note = "no positive root for the plane";
    return out;
  }
  const VectorXd b = delta + 4 * s * one;
  VectorXd psi = G * b;
  // D = -2 {I + c 1 psi^T G} R_D with c = 8 / (1 - 8 psi^T beta); its inverse by Sherman-Morrison.
  const double c = 8.0 / (1 - 8 * psi.dot(beta));
  const MatrixXd Dinv = -0.5 * RD.inverse() * (I - c / (1 + c * psi.dot(beta)) * one * psi.transpose() * G);
  return finishWhitened(H, b, S, Dinv, weighted, psi, std::sqrt(s));
}

HanebeckClassicResult hanebeckPointRecursive(const MatrixXd& C, const VectorXd& R, const MatrixXd& S) {
  // The paper's "true" quantities are approximated by the batch estimate, as in Section 2.
  const HanebeckClassicResult batch = hanebeckPoint(C, R, S, true);
  HanebeckClassicResult out;
  if (!batch.ok) return batch;
  const auto n = C.rows(), d = C.cols();
  const double r = batch.r;
  const MatrixXd H = 2 * C;
  VectorXd delta(n);
  for (Eigen::Index i = 0; i < n; ++i) delta(i) = C.row(i).squaredNorm() - R(i) * R(i);
  const MatrixXd RD = R.asDiagonal(), I = MatrixXd::Identity(n, n);
  // G, alpha, beta of the weighted first stage (the same W as the batch).
  const double rw = batch.rWeights;
  const MatrixXd W = (4 * (rw * I - RD) * S * (rw * I - RD)).inverse();
  const MatrixXd G = gainMatrix(H, W);
  const VectorXd alpha = G * delta, beta = G * R;
  const VectorXd psiT = alpha + 2 * r * beta;
  const VectorXd gamma = 2 * psiT / (2 * psiT.dot(beta) - r);
  const VectorXd eta = gamma / (1 - gamma.dot(beta));  // eq. 21
  // Transformed rows (eq. 23) and weights (eq. 22).
  MatrixXd hs(n, d);
  VectorXd ds(n), rs(n), w(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    hs.row(k) = 2 * C.row(k) + R(k) * eta.transpose();
    ds(k) = delta(k) + R(k) * eta.dot(alpha);
    rs(k) = R(k) + R(k) * eta.dot(beta);
    w(k) = 1.0 / (4 * (r - R(k)) * (r - R(k)) * S(k, k));
  }
  // Exact start from the first d rows, then weighted RLS (eq. 22) for the rest.
  const MatrixXd h0 = hs.topRows(d);
  const MatrixXd P0inv = h0.transpose() * w.head(d).asDiagonal() * h0;
  MatrixXd P = P0inv.inverse();
  VectorXd a = P * h0.transpose() * w.head(d).asDiagonal() * ds.head(d);
  VectorXd bb = P * h0.transpose() * w.head(d).asDiagonal() * rs.head(d);
  for (Eigen::Index k = d; k < n; ++k) {
    const VectorXd h = hs.row(k).transpose();
    P = P - (P * h * h.transpose() * P) / ((h.transpose() * P * h)(0) + 1.0 / w(k));
    a = a + w(k) * P * h * (ds(k) - h.dot(a));
    bb = bb + w(k) * P * h * (rs(k) - h.dot(bb));
  }
  out.psi = a + 2 * r * bb;
  out.r = r;
  // d_point from the transformed rows (eq. 24-25 with starred quantities).
  double sum = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double ek = ds(k) + 2 * r * rs(k) - hs.row(k).dot(out.psi);
    sum += w(k) * ek * ek;
  }
  out.d = 1.0 - sum;
  out.Spsi = out.d * P;
  out.ok = out.psi.allFinite();
  return out;
}

std::string hanebeckHypothesis(double dPoint, double dPlane) {
  const bool point = dPoint > 0 && dPoint <= 1, plane = dPlane > 0 && dPlane <= 1;
  if (point && plane) return "undecided";
  if (point) return "point";
  if (plane) return "plane";
  return "rejected";
}

}  // namespace glint::localizer
