#include "farm/samples/map_coding.h"

#include <algorithm>
#include <cmath>

namespace farm {

uint8_t OpticalDepthCode::encode(double tau) const {
  if (!(tau > 0)) return 0;  // also NaN
  const double c = 255.0 * std::log1p(tau / tau0) / std::log1p(tauMax / tau0);
  return uint8_t(std::lround(std::min(255.0, c)));
}

double OpticalDepthCode::decode(double code) const {
  return tau0 * std::expm1(std::clamp(code, 0.0, 255.0) / 255.0 * std::log1p(tauMax / tau0));
}

uint8_t encodeUnit(double v) { return uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

double polylog15(double a) {
  a = std::clamp(a, 0.0, 1.0);
  if (a <= 0.5) {
    double sum = 0, power = 1;
    for (int k = 1; k <= 60; ++k) {
      power *= a;
      sum += power / (double(k) * std::sqrt(double(k)));
    }
    return sum;
  }
  // Li_s(e^L) = Gamma(1 - s) (-L)^(s - 1) + sum_k zeta(s - k) L^k / k!, |L| < 2 pi.
  static const double zeta[] = {2.6123753486854883,     -1.4603545088095868,   -0.20788622497735243,
                                -0.025485201889833330,  0.0085169287778417460, 0.0044410113354790770,
                                -0.0030916692472157890, -0.0026714580198992158, 0.0027467679395368660,
                                0.0032690395726002208,  -0.0044160328730048920, -0.0066721722964666495,
                                0.011146122473942827};
  const double L = std::log(a);
  double sum = -2.0 * std::sqrt(M_PI) * std::sqrt(-L), term = 1;  // Gamma(-1/2) = -2 sqrt(pi)
  for (int k = 0; k < int(sizeof zeta / sizeof zeta[0]); ++k) {
    sum += zeta[k] * term;
    term *= L / double(k + 1);
  }
  return sum;
}

double opacityScale(double alpha, double peak) {
  if (!(alpha > 0) || !(peak > 0)) return 0;
  return polylog15(alpha) / polylog15(peak);
}

}  // namespace farm
