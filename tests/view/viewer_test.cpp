// The viewer's data, page and loopback server (the page itself is tested in
// a browser by browser_test.mjs).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/error.hpp"
#include "sim/scripted.hpp"
#include "sim/trajectory.hpp"
#include "view/local_server.hpp"
#include "view/page.hpp"
#include "view/viewer_data.hpp"

namespace coadm::view {

namespace fs = std::filesystem;

namespace {

sim::Trajectory record_episode(uint64_t seed) {
  sim::WorldConfig c = sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  c.scenario.obstacles = 6;
  c.episode.time_limit_s = 4;
  sim::World w(c, seed);
  sim::TrajectoryRecorder rec;
  w.set_observer(&rec);
  w.reset(seed);
  sim::PotentialFieldPolicy pol;
  std::vector<float> acts(28);
  while (!w.episode_over()) {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    w.step(acts);
  }
  return rec.trajectory(w);
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("coadm_view_test_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

std::vector<uint8_t> unbase64_bytes(const std::string& s) {
  const std::string raw = unbase64(s);
  return {raw.begin(), raw.end()};
}

// One HTTP exchange with the server on 127.0.0.1.
std::string http_exchange(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  ::shutdown(fd, SHUT_WR);
  std::string reply;
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(fd, buf, sizeof buf, 0)) > 0) reply.append(buf, static_cast<size_t>(n));
  ::close(fd);
  return reply;
}

}  // namespace

TEST(ViewData, Base64MatchesTheStandardAlphabetAndPadding) {
  EXPECT_EQ(base64("", 0), "");
  EXPECT_EQ(base64("f", 1), "Zg==");
  EXPECT_EQ(base64("fo", 2), "Zm8=");
  EXPECT_EQ(base64("foo", 3), "Zm9v");
  EXPECT_EQ(base64("foobar", 6), "Zm9vYmFy");
  const uint8_t all[3] = {0xfb, 0xff, 0xbf};
  EXPECT_EQ(base64(all, 3), "+/+/");
  // The decoder the frame renderer reads Chromium's screenshots with.
  EXPECT_EQ(unbase64("Zm9vYmFy"), "foobar");
  EXPECT_EQ(unbase64("Zm8="), "fo");
  EXPECT_EQ(unbase64("Zg=="), "f");
  EXPECT_EQ(unbase64("+/+/"), std::string("\xfb\xff\xbf"));
  EXPECT_THROW(unbase64("Zm9v!"), UserError);
}

TEST(ViewData, MethodComesFromTheEvaluationsFileNameElseTheFolder) {
  EXPECT_EQ(method_of("out/eval/trajectories/pico_multirotor_20_003.ctraj"), "pico");
  EXPECT_EQ(method_of("out/eval/trajectories/coadm-bc_fixedwing_10_000.ctraj"), "coadm-bc");
  EXPECT_EQ(method_of("x/my_method_fixedwing_50_120.ctraj"), "my_method");
  EXPECT_EQ(method_of("runs/sim-forest/episode_0000.ctraj"), "sim-forest");
  EXPECT_EQ(method_of("runs/fly/trajectories/episode_0001.ctraj"), "fly");
}

TEST(ViewData, FramesAndStatesAreTheFilesNumbersGroupedByScenario) {
  TempDir tmp;
  const sim::Trajectory a = record_episode(11), b = record_episode(12);
  const fs::path dir = tmp.path / "eval" / "trajectories";
  fs::create_directories(dir);
  sim::write_trajectory((dir / "apfcp_multirotor_6_000.ctraj").string(), a);
  sim::write_trajectory((dir / "orca_multirotor_6_000.ctraj").string(), a);
  sim::write_trajectory((dir / "apfcp_multirotor_6_001.ctraj").string(), b);
  const std::vector<std::string> files = trajectory_files((tmp.path / "eval").string());
  ASSERT_EQ(files.size(), 3u);
  const ViewData d = build_view_data(files);
  EXPECT_EQ(d.episodes, 3);
  EXPECT_TRUE(d.errors.empty());
  // Two seeds: seed 11 flown by two methods (one group), seed 12 by one.
  ASSERT_EQ(d.groups, 2);
  const auto& groups = d.json["groups"];
  EXPECT_EQ(groups[0]["episodes"].size() + groups[1]["episodes"].size(), 3u);
  const auto& e = d.json["episodes"][0];
  EXPECT_EQ(e["method"], "apfcp");
  EXPECT_EQ(e["obstacles"], 6);
  EXPECT_EQ(e["n_uav"], 7);
  EXPECT_EQ(e["n_frames"], a.n_frames());
  EXPECT_EQ(e["seed"], 11u);
  EXPECT_TRUE(e["metrics"].contains("vssim"));
  const std::vector<uint8_t> state = unbase64_bytes(e["state"].get<std::string>());
  ASSERT_EQ(state.size(), a.n_frames() * 7 * kViewStateFields * sizeof(float));
  std::vector<float> s(state.size() / sizeof(float));
  std::memcpy(s.data(), state.data(), state.size());
  for (size_t f : {size_t{0}, a.n_frames() / 2, a.n_frames() - 1}) {
    for (int i = 0; i < 7; ++i) {
      const double* u = a.uav(f, i);
      const float* v = &s[(f * 7 + static_cast<size_t>(i)) * kViewStateFields];
      EXPECT_FLOAT_EQ(v[0], static_cast<float>(u[0]));
      EXPECT_FLOAT_EQ(v[2], static_cast<float>(u[2]));
      EXPECT_FLOAT_EQ(v[5], static_cast<float>(u[8]));   // yaw
      EXPECT_FLOAT_EQ(v[6], static_cast<float>(u[16]));  // status
    }
  }
  // Thinning keeps the first and the last frame.
  const ViewData thin = build_view_data({files[0]}, 10);
  EXPECT_EQ(thin.json["episodes"][0]["n_frames"], 10);
  const std::vector<uint8_t> tb = unbase64_bytes(thin.json["episodes"][0]["time"].get<std::string>());
  float last = 0;
  std::memcpy(&last, tb.data() + 9 * sizeof(float), sizeof(float));
  EXPECT_FLOAT_EQ(last, static_cast<float>(a.time.back()));
}

TEST(ViewData, AnUnreadableFileIsListedWithItsReasonAndTheOthersShown) {
  TempDir tmp;
  const sim::Trajectory a = record_episode(3);
  sim::write_trajectory((tmp.path / "good.ctraj").string(), a);
  { std::ofstream(tmp.path / "junk.ctraj") << "not a trajectory"; }
  const ViewData d = build_view_data(trajectory_files(tmp.path.string()));
  EXPECT_EQ(d.episodes, 1);
  ASSERT_EQ(d.errors.size(), 1u);
  EXPECT_NE(d.errors[0].find("junk.ctraj"), std::string::npos);
  ASSERT_EQ(d.json["errors"].size(), 1u);
  EXPECT_NE(d.json["errors"][0]["message"].get<std::string>().find("not a valid COADM trajectory"), std::string::npos)
      << d.json["errors"][0]["message"];
  EXPECT_THROW(trajectory_files((tmp.path / "nowhere").string()), UserError);
  fs::create_directories(tmp.path / "empty");
  try {
    trajectory_files((tmp.path / "empty").string());
    FAIL() << "an empty folder was accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("no trajectory files"), std::string::npos) << e.what();
  }
  { std::ofstream(tmp.path / "empty" / "actor.pt") << "x"; }
  try {
    trajectory_files((tmp.path / "empty").string());
    FAIL() << "a run folder without trajectories was accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("fly its actor and view that: coadm eval"), std::string::npos) << e.what();
  }
}

TEST(ViewPage, InlinesScriptAndDataWithoutEndingTheScriptElement) {
  EXPECT_GT(viewer_script().size(), 100000u);  // three.js is in the bundle
  EXPECT_NE(page_template().find("<!--COADM_DATA-->"), std::string_view::npos);
  const std::string page = inline_page(R"({"note":"</script><b>"})");
  EXPECT_EQ(page.find("<!--COADM_DATA-->"), std::string::npos);
  EXPECT_EQ(page.find("<!--COADM_SCRIPT-->"), std::string::npos);
  EXPECT_NE(page.find(R"({"note":"<\/script><b>"})"), std::string::npos);
  // Every </script in the page closes one of the two elements it added.
  size_t closes = 0;
  for (size_t at = page.find("</script"); at != std::string::npos; at = page.find("</script", at + 1)) ++closes;
  EXPECT_EQ(closes, 2u);
  const std::string served = served_page();
  EXPECT_NE(served.find("src=\"viewer.js\""), std::string::npos);
}

TEST(LocalServer, AnswersItsPathsOnLoopbackAndRefusesTheRest) {
  LocalServer server(0, {{"/", {"text/html", "<p>hi</p>"}}, {"/data.json", {"application/json", "{}"}}});
  ASSERT_GT(server.port(), 0);
  std::atomic<bool> stop{false};
  std::thread t([&] { server.serve(&stop); });
  const int p = server.port();
  const std::string ok = http_exchange(p, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(ok.rfind("HTTP/1.1 200 OK", 0), 0u) << ok;
  EXPECT_NE(ok.find("Content-Length: 9"), std::string::npos);
  EXPECT_NE(ok.find("<p>hi</p>"), std::string::npos);
  EXPECT_NE(http_exchange(p, "GET /data.json?x=1 HTTP/1.1\r\n\r\n").find("application/json"), std::string::npos);
  const std::string head = http_exchange(p, "HEAD /index.html HTTP/1.1\r\n\r\n");
  EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_EQ(head.find("<p>hi</p>"), std::string::npos);
  EXPECT_EQ(http_exchange(p, "GET /../etc/passwd HTTP/1.1\r\n\r\n").rfind("HTTP/1.1 404", 0), 0u);
  EXPECT_EQ(http_exchange(p, "POST / HTTP/1.1\r\n\r\n").rfind("HTTP/1.1 405", 0), 0u);
  EXPECT_EQ(http_exchange(p, "garbage\r\n\r\n").rfind("HTTP/1.1 400", 0), 0u);
  EXPECT_EQ(http_exchange(p, "GET / HTTP/1.1\r\nX: " + std::string(20000, 'a') + "\r\n\r\n").rfind("HTTP/1.1 431", 0), 0u);
  EXPECT_EQ(http_exchange(p, "GET /").size(), 0u);  // closed before a whole request: no answer
  stop = true;
  t.join();
  EXPECT_EQ(server.answered(), 6);  // not the oversized one, nor the one cut short
  EXPECT_THROW(LocalServer(70000, {}), UserError);
  // A port in use is named.
  try {
    LocalServer a(0, {});
    LocalServer b(a.port(), {});
    FAIL() << "two servers on one port";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1"), std::string::npos) << e.what();
  }
}

}  // namespace coadm::view
