#include "glint/localizer/crlb.h"

#include <Eigen/Dense>
#include <cmath>

#include "glint/optics/ideal.h"

namespace glint::localizer {

Crlb cramerRao(const Array& a, const Vec3& p, ForwardModel model, double gain, const NoiseModel& noise, bool gainUnknown) {
  const int d = gainUnknown ? 4 : 3;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(d, d);
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  for (std::size_t e = 0; e < a.size(); ++e)
    for (std::size_t r = 0; r < a.size(); ++r) {
      const Vec3 ve = p - a.emitters[e], vr = p - a.receivers[r];
      const double de = ve.norm(), dr = vr.norm();
      Vec3 df;
      const double f = optics::idealPowerGradient(model, p, a.emitters[e], a.receivers[r], df);
      const double power = gain * f, sigma = noise.sigma(power);
      Eigen::VectorXd j(d);
      j.head<3>() = gain * df;
      if (gainUnknown) j(3) = power;  // d(g f)/d(log g)
      F += j * j.transpose() / (sigma * sigma);
      const Vec3 ds = ve / de + vr / dr;
      G += ds * ds.transpose();
    }
  Crlb c;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(F);
  if (!lu.isInvertible()) return c;
  const Eigen::MatrixXd inv = lu.inverse();
  c.cov = inv.topLeftCorner<3, 3>();
  c.sqrtTrace = std::sqrt(std::max(0.0, c.cov.trace()));
  Eigen::FullPivLU<Eigen::Matrix3d> lg(G);
  c.gdop = lg.isInvertible() ? std::sqrt(lg.inverse().trace()) : std::numeric_limits<double>::infinity();
  c.ok = c.cov.allFinite();
  return c;
}

}  // namespace glint::localizer
