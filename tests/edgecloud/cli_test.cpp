// The distributed commands' refusals, end to end through the coadm binary:
// bad broker URLs, password files others can read, a non-loopback broker
// without a password, bad run names, an edge with the wrong password
// (refused by the broker itself), launch options that are launch's own; and a
// short run of `coadm launch` to its step budget with the cloud's message
// counters and per-edge log.
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_coadm.hpp"
#include "core/files.hpp"
#include "support/redis_server.hpp"

namespace fs = std::filesystem;

namespace {

using Result = coadm::testing::CommandResult;
using coadm::testing::run_coadm;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

fs::path password_file(const std::string& name, const std::string& pw, mode_t mode) {
  const fs::path p = fs::temp_directory_path() / fmt::format("coadm_dist_cli_{}_{}", name, ::getpid());
  std::ofstream(p) << pw << "\n";
  ::chmod(p.c_str(), mode);
  return p;
}

const std::string kConfig = std::string(COADM_SOURCE_DIR) + "/tests/data/dist/tiny_dist.yaml";

}  // namespace

TEST(DistCli, RefusesBadBrokersPasswordsAndRunNames) {
  Result r = run_coadm("edge --broker localhost:6379 --run a");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "expected redis://[USER@]HOST:PORT")) << r.output;
  r = run_coadm("edge --broker redis://u:secret@127.0.0.1:6379 --run a");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "never from the URL")) << r.output;
  r = run_coadm("edge --broker redis://coadm-edge@10.1.2.3:6379 --run a");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "needs a user and a password")) << r.output;
  const fs::path open_file = password_file("open", "pw", 0644);
  r = run_coadm("edge --broker redis://coadm-edge@10.1.2.3:6379 --run a --password-file " + open_file.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "chmod 600")) << r.output;
  r = run_coadm("cloud --broker redis://127.0.0.1:6379 --run 'no spaces' --config " + kConfig);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "a run name is")) << r.output;
  r = run_coadm("edge --broker redis://127.0.0.1:6379 --run a --worlds 0");
  EXPECT_EQ(r.code, 2);
  r = run_coadm("edge --broker redis://127.0.0.1:6379 --run a --id 'x,y'");  // refused before any connection
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "--id 'x,y': an edge id is 1 to 64 letters")) << r.output;
  r = run_coadm("edge --broker redis://127.0.0.1:6379 --run a --id " + std::string(65, 'e'));
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "an edge id is 1 to 64")) << r.output;
  r = run_coadm("launch --edges 1 --out /tmp/coadm_dist_cli_x --broker redis://127.0.0.1:1");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "--broker is launch's to set")) << r.output;
  r = run_coadm("launch --edges 1 --out /tmp/coadm_dist_cli_x --password-file=/tmp/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "--password-file is launch's to set")) << r.output;
  r = run_coadm("launch --edges 1 --out '/tmp/coadm dist cli/'");  // not a run name
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "a run name is")) << r.output;
  EXPECT_FALSE(fs::exists("/tmp/coadm dist cli"));
  fs::remove(open_file);
}

TEST(DistCli, AnEdgeWithTheWrongPasswordIsRefusedByTheBroker) {
  coadm::testing::RedisServer server;
  const fs::path wrong = password_file("wrong", "not-the-password", 0600);
  const Result r = run_coadm(fmt::format("edge --broker redis://coadm-edge@127.0.0.1:{} --password-file {} --run a --quiet",
                                     server.port(), wrong.string()));
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.output, "refused the credentials")) << r.output;
  fs::remove(wrong);
}

TEST(DistCli, LaunchRunsToItsBudgetAndLogsEveryEdge) {
  const fs::path out = fs::temp_directory_path() / fmt::format("coadm_dist_cli_launch_{}", ::getpid());
  fs::remove_all(out);
  const Result r = run_coadm("launch --edges 2 --worlds 2 --out " + out.string() + " --config " + kConfig +
                         " --steps 3000 --no-plots --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "ACL users coadm-cloud and coadm-edge")) << r.output;
  EXPECT_TRUE(contains(r.output, "launch: done")) << r.output;
  const nlohmann::json broker = nlohmann::json::parse(coadm::read_file(out / "broker.json"));
  EXPECT_GT(broker["accepted"].get<int>(), 0);
  for (const auto& [reason, n] : broker["refused"].items()) EXPECT_EQ(n.get<int>(), 0) << reason;
  const std::string edges = coadm::read_file(out / "edges.csv");
  EXPECT_TRUE(contains(edges, ",edge-1,")) << edges;
  EXPECT_TRUE(contains(edges, ",edge-2,")) << edges;
  // Each edge ended by itself when the cloud published its final actor.
  for (const char* e : {"edge-1", "edge-2"}) {
    const std::string log = coadm::read_file(out / (std::string(e) + ".log"));
    EXPECT_TRUE(contains(log, "the cloud finished the run")) << log;
  }
  const nlohmann::json launch = nlohmann::json::parse(coadm::read_file(out / "launch.json"));
  EXPECT_FALSE(fs::exists(launch["tmp"].get<std::string>()));
  fs::remove_all(out);
}
