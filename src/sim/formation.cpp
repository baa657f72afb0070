#include "sim/formation.hpp"

#include <algorithm>
#include <cmath>

namespace coadm::sim {

using Eigen::Vector3d;

const char* to_string(FormationShape s) {
  switch (s) {
    case FormationShape::kHexagon: return "hexagon";
    case FormationShape::kLine: return "line";
    case FormationShape::kV: return "v";
    case FormationShape::kGrid: return "grid";
    case FormationShape::kCustom: return "custom";
  }
  return "?";
}

std::vector<Vector3d> formation_slots(const FormationConfig& f, int n) {
  std::vector<Vector3d> s;
  const double d = f.spacing_m;
  switch (f.shape) {
    case FormationShape::kHexagon:
      s.emplace_back(0, 0, 0);
      for (int k = 0; k < n - 1; ++k) {
        const double a = 2.0 * M_PI * k / (n - 1);
        s.emplace_back(d * std::cos(a), d * std::sin(a), 0);
      }
      break;
    case FormationShape::kLine:
      for (int k = 0; k < n; ++k) s.emplace_back(0, d * k, 0);
      break;
    case FormationShape::kV:
      s.emplace_back(0, 0, 0);
      for (int k = 1; k < n; ++k) {
        const int rank = (k + 1) / 2;
        const double side = (k % 2 == 1) ? 1.0 : -1.0;
        s.emplace_back(-d * rank * M_SQRT1_2, side * d * rank * M_SQRT1_2, 0);
      }
      break;
    case FormationShape::kGrid: {
      const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
      for (int k = 0; k < n; ++k) s.emplace_back(-d * (k / cols), d * (k % cols), 0);
      break;
    }
    case FormationShape::kCustom:
      s = f.custom_slots;
      break;
  }
  if (static_cast<int>(s.size()) > n) s.resize(static_cast<size_t>(n));
  // Centre on the mean so the formation centre is the swarm centroid.
  Vector3d mean = Vector3d::Zero();
  for (const auto& v : s) mean += v;
  if (!s.empty()) mean /= static_cast<double>(s.size());
  for (auto& v : s) v -= mean;
  return s;
}

std::vector<Vector3d> rotate_slots(const std::vector<Vector3d>& slots, double heading) {
  const double c = std::cos(heading), sn = std::sin(heading);
  std::vector<Vector3d> out;
  out.reserve(slots.size());
  for (const auto& v : slots) out.emplace_back(c * v.x() - sn * v.y(), sn * v.x() + c * v.y(), v.z());
  return out;
}

double formation_radius(const std::vector<Vector3d>& slots) {
  double r = 0;
  for (const auto& v : slots) r = std::max(r, v.norm());
  return r;
}

double distance_ssim(std::span<const double> x, std::span<const double> y) {
  const auto n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    mx += x[k];
    my += y[k];
  }
  mx /= n;
  my /= n;
  double sx = 0, sy = 0, sxy = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    sx += (x[k] - mx) * (x[k] - mx);
    sy += (y[k] - my) * (y[k] - my);
    sxy += (x[k] - mx) * (y[k] - my);
  }
  sx /= n;
  sy /= n;
  sxy /= n;
  const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
  const double range = *hi - *lo;
  const double c1 = 0.01 * range * 0.01 * range, c2 = 0.03 * range * 0.03 * range;
  return ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sx + sy + c2));
}

}  // namespace coadm::sim
