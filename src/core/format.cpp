#include "core/format.hpp"

#include <fmt/format.h>

#include <cmath>

namespace coadm {

std::string csv_number(double v, std::string_view missing) {
  return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string(missing);
}

std::string fixed_number(double v, int precision, std::string_view missing) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, precision) : std::string(missing);
}

}  // namespace coadm
