// One CSV file's columns in one table, on the model of
// metrics::metric_fields(): each column's key, how its cell is written from
// a row and, for files this project reads back, how the cell is read into
// one. The header, the rows and the reader all iterate the same table, so a
// column cannot be added to one of them and forgotten in another.
//
//   CsvTable<Row> t;
//   t.fixed("wall_s", [](const Row& r) { return r.wall_s; }, 2)   // write only
//    .field("episode", [](Row& r) -> int& { return r.episode; }); // write and read
//   t.header(); t.row(r); t.parse(cells);
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/format.hpp"

namespace coadm {

template <class Row>
struct CsvColumn {
  std::string key;
  std::function<std::string(const Row&)> write;
  std::function<void(Row&, const std::string&)> read;  // empty: the project never reads it back
};

template <class Row>
class CsvTable {
 public:
  CsvTable& add(CsvColumn<Row> c) {
    cols_.push_back(std::move(c));
    return *this;
  }
  // A number written with csv_number (6 significant digits, "nan" when not finite).
  template <class Get>
  CsvTable& number(std::string key, Get get) {
    return add({std::move(key), [get](const Row& r) { return csv_number(static_cast<double>(get(r))); }, {}});
  }
  // A number with a fixed count of decimals.
  template <class Get>
  CsvTable& fixed(std::string key, Get get, int precision) {
    return add({std::move(key),
                [get, precision](const Row& r) { return fmt::format("{:.{}f}", get(r), precision); }, {}});
  }
  // An integer or a text, as it is.
  template <class Get>
  CsvTable& plain(std::string key, Get get) {
    return add({std::move(key), [get](const Row& r) { return fmt::format("{}", get(r)); }, {}});
  }
  // A field written and read back: ref(row) is a reference to it. Texts as
  // they are, bools as 1/0, integers in decimal, doubles with csv_number
  // ("nan" and an empty cell read as NaN).
  template <class Ref>
  CsvTable& field(std::string key, Ref ref) {
    using T = std::remove_reference_t<decltype(ref(std::declval<Row&>()))>;
    CsvColumn<Row> c;
    c.key = std::move(key);
    c.write = [ref](const Row& r) { return cell(ref(const_cast<Row&>(r))); };
    c.read = [ref](Row& r, const std::string& s) { ref(r) = parse_cell<T>(s); };
    return add(std::move(c));
  }

  const std::vector<CsvColumn<Row>>& columns() const { return cols_; }
  size_t size() const { return cols_.size(); }

  std::string header() const {
    std::string h;
    for (size_t k = 0; k < cols_.size(); ++k) h += (k ? "," : "") + cols_[k].key;
    return h;
  }
  // One row, without its newline.
  std::string row(const Row& r) const {
    std::string s;
    for (size_t k = 0; k < cols_.size(); ++k) {
      if (k) s += ',';
      s += cols_[k].write(r);
    }
    return s;
  }
  // The row of `cells` (one per column; every column must be readable).
  // Throws std::invalid_argument or std::out_of_range on a malformed cell or
  // a wrong count, for the caller to name the file and line.
  Row parse(const std::vector<std::string>& cells) const {
    if (cells.size() != cols_.size()) {
      throw std::invalid_argument(fmt::format("expected {} columns, found {}", cols_.size(), cells.size()));
    }
    Row r{};
    for (size_t k = 0; k < cols_.size(); ++k) {
      if (!cols_[k].read) throw std::invalid_argument("column " + cols_[k].key + " is not read back");
      cols_[k].read(r, cells[k]);
    }
    return r;
  }

 private:
  template <class T>
  static std::string cell(const T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      return v ? "1" : "0";
    } else if constexpr (std::is_floating_point_v<T>) {
      return csv_number(v);
    } else {
      return fmt::format("{}", v);
    }
  }
  template <class T>
  static T parse_cell(const std::string& s) {
    if constexpr (std::is_same_v<T, std::string>) {
      return s;
    } else if constexpr (std::is_same_v<T, bool>) {
      if (s != "0" && s != "1") throw std::invalid_argument("not 0 or 1: " + s);
      return s == "1";
    } else if constexpr (std::is_floating_point_v<T>) {
      if (s.empty() || s == "nan") return std::nan("");
      size_t used = 0;
      const double v = std::stod(s, &used);
      if (used != s.size()) throw std::invalid_argument("not a number: " + s);
      return static_cast<T>(v);
    } else if constexpr (std::is_unsigned_v<T>) {
      size_t used = 0;
      if (!s.empty() && s[0] == '-') throw std::out_of_range("negative: " + s);
      const unsigned long long v = std::stoull(s, &used);
      if (used != s.size()) throw std::invalid_argument("not an integer: " + s);
      if (v > static_cast<unsigned long long>(std::numeric_limits<T>::max())) throw std::out_of_range(s);
      return static_cast<T>(v);
    } else {
      size_t used = 0;
      const long long v = std::stoll(s, &used);
      if (used != s.size()) throw std::invalid_argument("not an integer: " + s);
      if (v < static_cast<long long>(std::numeric_limits<T>::min()) ||
          v > static_cast<long long>(std::numeric_limits<T>::max())) {
        throw std::out_of_range(s);
      }
      return static_cast<T>(v);
    }
  }

  std::vector<CsvColumn<Row>> cols_;
};

}  // namespace coadm
