#include "core/progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

namespace coadm {

namespace {

std::string drawn(const std::function<void(std::FILE*)>& use) {
  std::FILE* f = std::tmpfile();
  use(f);
  std::fflush(f);
  std::rewind(f);
  std::string out;
  char buf[512];
  while (size_t n = std::fread(buf, 1, sizeof buf, f)) out.append(buf, n);
  std::fclose(f);
  return out;
}

}  // namespace

TEST(Progress, TheFinalLineCarriesCountsAndTime) {
  const std::string out = drawn([](std::FILE* f) {
    Progress p("work", 10, "items", f);
    p.update(4);
    p.finish("all good");
  });
  EXPECT_NE(out.find("work 4/10 items (40%)"), std::string::npos) << out;
  EXPECT_NE(out.find("took 00:00"), std::string::npos) << out;
  EXPECT_NE(out.find("all good"), std::string::npos) << out;
}

TEST(Progress, RestartContinuesTheSameLineWithTheNextStage) {
  const std::string out = drawn([](std::FILE* f) {
    Progress p("stage 1", 10, "run-s", f);
    p.update(10);
    p.restart("stage 2", 4, "episodes");
    p.update(2);
    p.finish("done");
  });
  // Not a terminal: only the final line is written (no redraw within 5 s), and it is the last stage's.
  EXPECT_EQ(out.find("stage 1"), std::string::npos) << out;
  EXPECT_NE(out.find("stage 2 2/4 episodes (50%)"), std::string::npos) << out;
  EXPECT_NE(out.find("done"), std::string::npos) << out;
}

}  // namespace coadm
