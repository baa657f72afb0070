#include "core/yaml.hpp"

#include <gtest/gtest.h>

namespace coadm {

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(YamlMap, ReadsTypedValuesAndKeepsDefaults) {
  auto m = YamlMap::parse("a: 2.5\nb: 3\nflag: true\nname: x\nv: [1, 2, 3]\n", "t.yaml");
  double a = 0, missing = 9;
  int b = 0;
  bool flag = false;
  std::string name;
  std::array<double, 3> v{};
  m.get("a", a, Positive{});
  m.get("b", b);
  m.get("flag", flag);
  m.get("name", name);
  m.get("v", v);
  m.get("missing", missing);
  m.finish();
  EXPECT_EQ(a, 2.5);
  EXPECT_EQ(b, 3);
  EXPECT_TRUE(flag);
  EXPECT_EQ(name, "x");
  EXPECT_EQ(v[2], 3.0);
  EXPECT_EQ(missing, 9.0);
}

TEST(YamlMap, ErrorsNameFileKeyAndValue) {
  auto m = YamlMap::parse("mass_kg: -1\nsub: {speed: fast}\n", "air.yaml");
  double mass = 1;
  EXPECT_EQ(error_of([&] { m.get("mass_kg", mass, Positive{}); }),
            "air.yaml: key 'mass_kg' = '-1': must be positive");
  auto sub = m.child("sub");
  double speed = 0;
  EXPECT_EQ(error_of([&] { sub.get("speed", speed); }),
            "air.yaml: key 'sub.speed' = 'fast': expected a finite number");
}

TEST(YamlMap, AKeyGivenTwiceIsRejected) {
  // yaml-cpp would keep the first value and silently drop the second.
  EXPECT_EQ(error_of([] { YamlMap::parse("noise: 0.8\nother: 1\nnoise: 0.1\n", "t.yaml"); }),
            "t.yaml: key 'noise' = '0.1': key given twice (only one value can apply)");
  auto m = YamlMap::parse("sub: {a: 1, b: 2}\nsub2: {a: 1, a: 3}\n", "n.yaml");
  EXPECT_NO_THROW(m.child("sub"));
  EXPECT_EQ(error_of([&] { m.child("sub2"); }),
            "n.yaml: key 'sub2.a' = '3': key given twice (only one value can apply)");
}

TEST(YamlMap, AComplexKeyIsRefusedNotLeftToYamlCpp) {
  // Found by the config fuzz target: `? ...` made a key finish() could not
  // convert, and yaml-cpp's own exception escaped the loader.
  EXPECT_EQ(error_of([] { YamlMap::parse("? [a, b]\n: 1\n", "k.yaml"); }),
            "k.yaml: key '(key)' = '[a, b]': a key must be a plain name");
  EXPECT_THROW(YamlMap::parse("outer:\n  ? {x: 1}\n  : 2\n", "k.yaml").child("outer"), ConfigError);
}

TEST(YamlMap, UnknownKeyIsRejected) {
  auto m = YamlMap::parse("mass: 1\nmas_kg: 2\n", "f.yaml");
  double mass = 0;
  m.get("mass", mass);
  EXPECT_EQ(error_of([&] { m.finish(); }), "f.yaml: key 'mas_kg' = '2': unknown key");
}

TEST(YamlMap, RangeIntegerChoiceAndMissingFile) {
  auto m = YamlMap::parse("n: 2.5\nk: 12\nmode: loop\n", "r.yaml");
  int n = 0, k = 0;
  std::string mode;
  EXPECT_NE(error_of([&] { m.get("n", n); }).find("expected an integer"), std::string::npos);
  EXPECT_NE(error_of([&] { m.get("k", k, Range{0, 10}); }).find("'k' = '12': must be in [0, 10]"),
            std::string::npos);
  EXPECT_NE(error_of([&] { m.get_choice("mode", mode, {"loiter", "remove"}); })
                .find("expected one of: loiter, remove"),
            std::string::npos);
  EXPECT_NE(error_of([] { YamlMap::load("/nonexistent/x.yaml"); }).find("config file not found"),
            std::string::npos);
}

}  // namespace coadm
