// The project's number formatter: every number a file or a table shows goes
// through one of these two, so a column never changes its look by accident.
#pragma once

#include <string>
#include <string_view>

namespace coadm {

// A CSV cell: 6 significant digits ("{:.6g}"); a non-finite value as `missing`.
std::string csv_number(double v, std::string_view missing = "nan");
// A number for people: `precision` decimals; a non-finite value as `missing`.
std::string fixed_number(double v, int precision, std::string_view missing = "-");

}  // namespace coadm
