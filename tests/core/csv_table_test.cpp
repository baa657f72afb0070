#include "core/csv_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/files.hpp"
#include "core/format.hpp"

namespace coadm {

namespace {

struct Row {
  std::string name;
  bool ok = false;
  int count = 0;
  uint64_t seed = 0;
  double value = 0;
  double wall = 0;
};

CsvTable<Row> table() {
  CsvTable<Row> t;
  t.field("name", [](Row& r) -> auto& { return r.name; })
      .field("ok", [](Row& r) -> auto& { return r.ok; })
      .field("count", [](Row& r) -> auto& { return r.count; })
      .field("seed", [](Row& r) -> auto& { return r.seed; })
      .field("value", [](Row& r) -> auto& { return r.value; });
  return t;
}

}  // namespace

TEST(CsvTable, HeaderRowsAndReaderFollowOneTable) {
  const CsvTable<Row> t = table();
  EXPECT_EQ(t.header(), "name,ok,count,seed,value");
  const Row r{"pico", true, -3, 18446744073709551615ull, 0.1234567, 0};
  EXPECT_EQ(t.row(r), "pico,1,-3,18446744073709551615,0.123457");
  const Row back = t.parse(split_fields(t.row(r)));
  EXPECT_EQ(back.name, "pico");
  EXPECT_TRUE(back.ok);
  EXPECT_EQ(back.count, -3);
  EXPECT_EQ(back.seed, 18446744073709551615ull);
  EXPECT_DOUBLE_EQ(back.value, 0.123457);
  // A non-finite number is written "nan" and read back as NaN, as is an empty cell.
  Row n = r;
  n.value = std::nan("");
  EXPECT_EQ(t.row(n), "pico,1,-3,18446744073709551615,nan");
  EXPECT_TRUE(std::isnan(t.parse(split_fields("a,0,1,2,")).value));
}

TEST(CsvTable, MalformedCellsAndCountsAreRefused) {
  const CsvTable<Row> t = table();
  EXPECT_THROW(t.parse(split_fields("a,1,2,3")), std::invalid_argument);           // a column short
  EXPECT_THROW(t.parse(split_fields("a,1,2,3,4,5")), std::invalid_argument);       // one too many
  EXPECT_THROW(t.parse(split_fields("a,yes,2,3,4")), std::invalid_argument);       // not a bool
  EXPECT_THROW(t.parse(split_fields("a,1,2x,3,4")), std::invalid_argument);        // trailing junk
  EXPECT_THROW(t.parse(split_fields("a,1,99999999999,3,4")), std::out_of_range);   // beyond int
  EXPECT_THROW(t.parse(split_fields("a,1,2,-3,4")), std::out_of_range);            // negative seed
  EXPECT_THROW(t.parse(split_fields("a,1,2,3,4.5.6")), std::invalid_argument);     // not a number
}

TEST(CsvTable, WriteOnlyColumnsAndFormats) {
  CsvTable<Row> t;
  t.fixed("wall_s", [](const Row& r) { return r.wall; }, 2)
      .number("value", [](const Row& r) { return r.value; })
      .plain("name", [](const Row& r) { return r.name; });
  const Row r{"x", false, 0, 0, 1e-9, 12.345};
  EXPECT_EQ(t.row(r), "12.35,1e-09,x");
  EXPECT_THROW(t.parse(split_fields("1,2,x")), std::invalid_argument);  // not read back
}

TEST(Format, OneFormatterForCellsAndOneForPeople) {
  EXPECT_EQ(csv_number(1234567.0), "1.23457e+06");
  EXPECT_EQ(csv_number(std::nan("")), "nan");
  EXPECT_EQ(csv_number(INFINITY, ""), "");
  EXPECT_EQ(fixed_number(2.0 / 3.0, 3), "0.667");
  EXPECT_EQ(fixed_number(std::nan(""), 3), "-");
}

}  // namespace coadm
