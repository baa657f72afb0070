// End-to-end tests of the coadm binary: exit codes, messages, output files.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "core/files.hpp"
#include "support/run_coadm.hpp"
#include "sim/trajectory.hpp"

namespace fs = std::filesystem;

namespace {

using Result = coadm::testing::CommandResult;
Result run(const std::string& args) { return coadm::testing::run_coadm(args); }

fs::path tmpdir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("coadm_cli_test_" + name);
  fs::remove_all(d);
  return d;
}

// Starts coadm with args (no shell) writing stdout and stderr to log.
pid_t start_coadm(std::vector<std::string> args, const fs::path& log) {
  const std::string exe = std::string(COADM_BINARY_DIR) + "/src/cli/coadm";
  args.insert(args.begin(), exe);
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (!std::freopen(log.c_str(), "w", stdout) || !std::freopen(log.c_str(), "a", stderr)) _exit(127);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Lines of a file (0 when it does not exist).
int lines_of(const fs::path& f) {
  std::ifstream in(f);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

// Waits (bounded, 120 s) until pred holds.
template <class Pred>
bool wait_until(Pred pred) {
  for (int i = 0; i < 1200; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

// Waits (bounded) for pid; its status, or SIGKILL and -1 when it did not end.
int wait_or_kill(pid_t pid) {
  int status = 0;
  if (wait_until([&] { return ::waitpid(pid, &status, WNOHANG) == pid; })) return status;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

std::string read_all(const fs::path& f) {
  std::ifstream in(f);
  return {(std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST(Coadm, SimWritesTrajectoryAndSummary) {
  const fs::path out = tmpdir("sim");
  const Result r = run("sim --scenario forest --obstacles 30 --uav multirotor --seed 1 --out " +
                       out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("episode 0:"), std::string::npos) << r.output;
  std::ifstream in(out / "summary.json");
  const auto s = nlohmann::json::parse(in);
  EXPECT_EQ(s["obstacles"].get<int>(), 30);
  ASSERT_EQ(s["episodes"].size(), 1u);
  const auto& e = s["episodes"][0];
  for (const char* k : {"success", "crashes", "time_s", "path_length_m", "done_time_s", "end"}) {
    EXPECT_TRUE(e.contains(k)) << k;
  }
  EXPECT_EQ(e["path_length_m"].size(), 7u);
  const auto t = coadm::sim::read_trajectory((out / "episode_0000.ctraj").string());
  EXPECT_EQ(t.header["scenario"]["obstacles"].size(), 32u);  // and the geofence walls, marked
  EXPECT_EQ(t.header["scenario"]["obstacles"][31]["geofence"], true);
  EXPECT_FALSE(t.header["scenario"]["obstacles"][29].contains("geofence"));
  EXPECT_GT(t.n_frames(), 10u);
  // The trajectory's result equals the summary's.
  EXPECT_EQ(t.header["result"]["end"], e["end"]);
  EXPECT_TRUE(fs::exists(out / "episode_0000.png")) << r.output;  // the plot
  const Result info = run("traj " + (out / "episode_0000.ctraj").string());
  EXPECT_EQ(info.code, 0) << info.output;
  EXPECT_NE(info.output.find("30 obstacles within a geofence at |y| = 17.8 m"), std::string::npos) << info.output;
  // CSV export: a header plus one row per frame and UAV.
  const Result csv = run("traj " + (out / "episode_0000.ctraj").string() + " --csv " +
                         (out / "t.csv").string());
  ASSERT_EQ(csv.code, 0) << csv.output;
  std::ifstream cin(out / "t.csv");
  std::string header;
  std::getline(cin, header);
  EXPECT_EQ(header.rfind("t,uav,pos.x,pos.y,pos.z,", 0), 0u) << header;
  size_t lines = 0;
  for (std::string l; std::getline(cin, l);) ++lines;
  EXPECT_EQ(lines, t.n_frames() * 7);
}

// Paths reach the plot scripts as arguments, never pasted into a shell
// command: a quote and a semicolon in --out run nothing.
TEST(Coadm, AnOutputPathWithAQuoteRunsNoCommand) {
  const fs::path base = tmpdir("quote");
  fs::create_directories(base);
  const fs::path injected = base / "injected";
  const fs::path out = base / ("it's; touch " + injected.string() + "; echo '");
  const Result r = run("sim --obstacles 10 --seed 1 --out \"" + out.string() + "\"");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "episode_0000.png")) << r.output;  // the plot script ran on the path
  EXPECT_FALSE(fs::exists(injected));
}

TEST(Coadm, BadInputGivesClearErrorAndExitCode2) {
  const fs::path out = tmpdir("bad");
  Result r = run("sim --uav helicopter --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown airframe 'helicopter'"), std::string::npos) << r.output;
  r = run("sim --scenario /nonexistent/world.yaml --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("/nonexistent/world.yaml"), std::string::npos) << r.output;
  r = run("sim --obstacles -4");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--obstacles"), std::string::npos) << r.output;
  r = run("sim --no-such-flag");
  EXPECT_EQ(r.code, 2);
  // A config error names file, key and value.
  fs::create_directories(out);
  const fs::path bad = out / "bad.yaml";
  std::ofstream(bad) << "episode:\n  decision_dt_s: 0.125\n";
  r = run("check-config --scenario " + bad.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find(bad.string() + ": key 'episode.decision_dt_s' = '0.125'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

TEST(Coadm, NumbersOutsideTheirRangeAreRefusedByOptionName) {
  // Each option's range, checked before anything runs or is written: exit
  // 2 and a message naming the option and the range.
  const fs::path out = tmpdir("ranges");
  const std::pair<const char*, const char*> cases[] = {
      {"sim --episodes 0", "--episodes"},
      {"eval --method pico --episodes 0", "--episodes"},
      {"eval --method pico --threads 0", "--threads"},
      {"experiment ablation --threshold 2", "--threshold"},
      {"train --preset smoke --steps 0", "--steps"},
      {"train --preset smoke --minutes -1", "--minutes"},
      {"train --preset smoke --envs 0", "--envs"},
      {"experiment paper --parallel 0", "--parallel"},
      {"edge --broker redis://127.0.0.1:1 --run x --worlds 0", "--worlds"},
  };
  for (const auto& [args, option] : cases) {
    const Result r = run(std::string(args) + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(option), std::string::npos) << args << "\n" << r.output;
    EXPECT_NE(r.output.find("not in range"), std::string::npos) << args << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(out));
  // --resume of a folder that holds no run: refused, the folder left as it was.
  fs::create_directories(out);
  const Result r = run("train --preset smoke --resume --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no checkpoint to resume"), std::string::npos) << r.output;
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().filename(), ".lock") << "a refused resume wrote " << e.path();  // the released flock
  }
}

TEST(Coadm, ViewRefusesBadInputByNameAndKeepsWhatWasWritten) {
  const fs::path out = tmpdir("view");
  Result r = run("sim --obstacles 4 --plots 0 --out " + (out / "sim").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path html = out / "replay.html";
  r = run("view " + (out / "sim").string() + " --out " + html.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 episodes in 1 scenario groups"), std::string::npos) << r.output;
  const auto size = fs::file_size(html);
  r = run("view " + (out / "nowhere").string() + " --out " + html.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("nowhere: no such file or folder"), std::string::npos) << r.output;
  fs::create_directories(out / "empty");
  r = run("view " + (out / "empty").string() + " --out " + html.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("no trajectory files (.ctraj)"), std::string::npos) << r.output;
  { std::ofstream(out / "empty" / "x.ctraj") << "COADMTRJ"; }
  r = run("view " + (out / "empty").string() + " --out " + html.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("x.ctraj"), std::string::npos) << r.output;
  r = run("view " + (out / "sim").string() + " --mode sideways --out " + html.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--mode 'sideways'"), std::string::npos) << r.output;
  r = run("view " + (out / "sim").string() + " --follow uav3 --out " + html.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--follow 'uav3'"), std::string::npos) << r.output;
  r = run("view " + (out / "sim").string() + " --fps 0 --frames " + (out / "frames").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--fps"), std::string::npos) << r.output;
  r = run("view " + (out / "sim").string() + " --size 12 --frames " + (out / "frames").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--size '12'"), std::string::npos) << r.output;
  r = run("view " + (out / "sim").string() + " --group 5 --frames " + (out / "frames").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--group 5: the trajectories form 1 scenario groups"), std::string::npos) << r.output;
  r = run("view " + (out / "sim").string() + " --port 70000");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--port"), std::string::npos) << r.output;
  if (!fs::exists("/usr/bin/ffmpeg") && !fs::exists("/usr/local/bin/ffmpeg")) {
    r = run("view " + (out / "sim").string() + " --video " + (out / "v.mp4").string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--video needs ffmpeg"), std::string::npos) << r.output;
  }
  EXPECT_EQ(fs::file_size(html), size);  // the page written first is intact
}

TEST(Coadm, HelpAndDescribeObs) {
  Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* sub : {"sim", "describe-obs", "check-config", "traj", "metrics", "eval"}) {
    EXPECT_NE(r.output.find(sub), std::string::npos) << sub;
  }
  r = run("describe-obs --uav fixedwing");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("local observation: 131 floats"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("global state: 148 floats"), std::string::npos) << r.output;
}

TEST(Coadm, EvalWritesCsvReportAndPlotsAndMetricsReadsTrajectories) {
  const fs::path out = tmpdir("eval");
  Result r = run("eval --method apfcp,reference --uav multirotor --obstacles 5,10 --episodes 1 "
                 "--save-trajectories --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"episodes.csv", "aggregate.csv", "report.md", "vssim.png",
                        "completion_time.png", "extra_distance.png", "curvature.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f << "\n" << r.output;
  }
  EXPECT_NE(r.output.find("4 episodes (4 run now, 0 from an earlier run)"), std::string::npos) << r.output;
  // Running it again resumes: nothing left to run.
  r = run("eval --method apfcp,reference --uav multirotor --obstacles 5,10 --episodes 1 --no-plots "
          "--out " + out.string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("4 episodes (0 run now, 4 from an earlier run)"), std::string::npos) << r.output;
  // coadm metrics on the saved trajectories.
  const fs::path traj = out / "trajectories" / "apfcp_multirotor_5_000.ctraj";
  ASSERT_TRUE(fs::exists(traj));
  r = run("metrics " + traj.string() + " --json " + (out / "m.json").string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("Formation dissimilarity VSSIM = 1 - SSIM (Eq. 18)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("strict success"), std::string::npos) << r.output;
  std::ifstream in(out / "m.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["aggregate"]["episodes"].get<int>(), 1);
  EXPECT_TRUE(j["aggregate"].contains("strict_success_rate")) << j.dump();
  // The aggregation of `coadm eval`: a failed episode has no VSSIM mean
  // (n counts the successful episodes), a successful one its own.
  const bool ok = j["episodes"][0]["success"].get<bool>();
  EXPECT_EQ(j["aggregate"]["vssim"]["n"].get<int>(), ok ? 1 : 0) << j.dump();
  EXPECT_TRUE(fs::exists(out / "paired.csv"));
}

TEST(Coadm, EvalAndMetricsRejectBadInput) {
  Result r = run("eval --method apfcp,nosuch --out /tmp/coadm_cli_bad_eval");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown method 'nosuch'"), std::string::npos) << r.output;
  r = run("eval --method apfcp --params apfcp=/nonexistent.yaml --out /tmp/coadm_cli_bad_eval");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("/nonexistent.yaml"), std::string::npos) << r.output;
  r = run("eval --method apfcp --params apfcp --out /tmp/coadm_cli_bad_eval");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("METHOD=FILE"), std::string::npos) << r.output;
  r = run("metrics /nonexistent.ctraj");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("/nonexistent.ctraj"), std::string::npos) << r.output;
  // A negative seed is refused, not wrapped around to 2^64 - 1 (issue 23).
  for (const char* cmd : {"eval --method apfcp --seed -1 --out /tmp/coadm_cli_bad_eval", "sim --seed -3",
                          "fly --seed -1", "train --preset smoke --seed -2 --out /tmp/coadm_cli_bad_eval"}) {
    r = run(cmd);
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.output;
    EXPECT_NE(r.output.find("--seed"), std::string::npos) << cmd << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists("/tmp/coadm_cli_bad_eval/episodes.csv"));
}

TEST(Coadm, TrainSmokeThenEvalTheActorBesideTheBaselines) {
  const fs::path out = tmpdir("train");
  const std::string cfg = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  const Result r = run("train --config " + cfg +
                       " --preset smoke --obstacles 10 --envs 2 --pool 1024 --save-replay --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("final evaluation"), std::string::npos) << r.output;
  {
    std::ifstream rj(out / "run.json");
    const std::string run_json((std::istreambuf_iterator<char>(rj)), std::istreambuf_iterator<char>());
    // --pool sizes both pools over the preset's (smoke: 2,000), and run.json says so.
    EXPECT_NE(run_json.find("\"safety_buffer\": 1024"), std::string::npos) << run_json;
    EXPECT_NE(run_json.find("\"danger_buffer\": 1024"), std::string::npos) << run_json;
    EXPECT_NE(run_json.find("\"save_replay\": true"), std::string::npos) << run_json;
    EXPECT_NE(run_json.find("\"n_step\": 5"), std::string::npos) << run_json;
    // The world's reward as trained: the planner-free file caps progress at 85% of the top speed.
    EXPECT_NE(run_json.find("\"progress_speed_frac\": 0.85"), std::string::npos) << run_json;
    // The per-UAV reward's weights as trained.
    EXPECT_NE(run_json.find("\"w_formation\": 0.05"), std::string::npos) << run_json;
    // ... and its speed term compares speeds (speed_term: velocity is a lever arm only).
    EXPECT_NE(run_json.find("\"speed_term\": \"speed\""), std::string::npos) << run_json;
  }
  EXPECT_NE(r.output.find("steps/s"), std::string::npos) << r.output;  // the progress line
  ASSERT_TRUE(fs::exists(out / "actor.pt"));
  EXPECT_GT(fs::file_size(out / "learning_curves.png"), 10000u);
  const Result no_pool = run("train --config " + cfg + " --preset smoke --pool 0 --out " + tmpdir("pool0").string());
  EXPECT_EQ(no_pool.code, 2) << no_pool.output;
  EXPECT_NE(no_pool.output.find("--pool"), std::string::npos) << no_pool.output;
  // Second start without --resume: refused, exit 2.
  const Result again = run("train --config " + cfg + " --preset smoke --out " + out.string());
  EXPECT_EQ(again.code, 2) << again.output;
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;

  const fs::path ev = tmpdir("train_eval");
  const Result e = run("eval --method coadm,apfcp --policy " + (out / "actor.pt").string() +
                       " --uav multirotor --obstacles 10 --episodes 1 --no-plots --out " + ev.string());
  ASSERT_EQ(e.code, 0) << e.output;
  std::ifstream rows(ev / "episodes.csv");
  std::string all((std::istreambuf_iterator<char>(rows)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("coadm,multirotor"), std::string::npos) << all;
  EXPECT_NE(all.find("apfcp,multirotor"), std::string::npos) << all;

  // The planner-free actor is not COADM-BC: refused under that name, exit 2.
  const Result as_bc = run("eval --method coadm-bc --policy " + (out / "actor.pt").string() +
                           " --uav multirotor --obstacles 10 --episodes 1 --no-plots --out " + tmpdir("as_bc").string());
  EXPECT_EQ(as_bc.code, 2) << as_bc.output;
  EXPECT_NE(as_bc.output.find("trained with no planner"), std::string::npos) << as_bc.output;
  // A multi-rotor actor for the fixed-wing, no --policy, an unreadable one: exit 2.
  const Result fw = run("eval --method coadm --policy " + (out / "actor.pt").string() +
                        " --uav fixedwing --obstacles 10 --episodes 1 --no-plots --out " + tmpdir("fw").string());
  EXPECT_EQ(fw.code, 2) << fw.output;
  EXPECT_NE(fw.output.find("multirotor"), std::string::npos) << fw.output;
  const Result none = run("eval --method coadm --episodes 1 --out " + tmpdir("none").string());
  EXPECT_EQ(none.code, 2) << none.output;
  const fs::path junk = tmpdir("junk");
  fs::create_directories(junk);
  std::ofstream(junk / "actor.pt") << "not an actor";
  const Result bad = run("eval --method coadm --policy " + (junk / "actor.pt").string() +
                         " --episodes 1 --out " + (junk / "ev").string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("not a COADM file"), std::string::npos) << bad.output;
  // Bad training input.
  EXPECT_EQ(run("train --config " + cfg + " --preset huge").code, 2);
  EXPECT_EQ(run("train --config /nonexistent.yaml").code, 2);
  const fs::path badcfg = junk / "bad.yaml";
  std::ofstream(badcfg) << "gamma: 2.5\n";
  const Result g = run("train --config " + badcfg.string() + " --out " + (junk / "run").string());
  EXPECT_EQ(g.code, 2) << g.output;
  EXPECT_NE(g.output.find("gamma"), std::string::npos) << g.output;
}

// Ctrl-C stops `coadm train` with its actor and checkpoint written and exit
// code 130, never 0: a script or an experiment that waits for it must not take
// an interrupted run for a finished one. The same command with --resume
// finishes it. SIGTERM (a scheduler's or a shutdown's stop) saves like
// Ctrl-C; the test sends it.
TEST(Coadm, AnInterruptedTrainingExits130AndResumes) {
  const fs::path out = tmpdir("interrupt");
  const std::string cfg = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  fs::create_directories(out);
  const fs::path log = out / "stdout.log";
  const pid_t pid = start_coadm({"train", "--config", cfg, "--preset", "smoke", "--obstacles", "10", "--envs", "2",
                                 "--steps", "100000000", "--minutes", "30", "--no-plots", "--quiet", "--out",
                                 out.string()},
                                log);
  ASSERT_GE(pid, 0);
  // Its first training-log row: the run is under way.
  const bool started = wait_until([&] { return lines_of(out / "train_log.csv") >= 2; });
  ::kill(pid, SIGTERM);
  const int status = wait_or_kill(pid);
  ASSERT_TRUE(started);
  const std::string printed = read_all(log);
  ASSERT_NE(status, -1) << printed;
  ASSERT_TRUE(WIFEXITED(status)) << printed;
  EXPECT_EQ(WEXITSTATUS(status), 130) << printed;
  EXPECT_NE(printed.find("interrupted: the run stopped at"), std::string::npos) << printed;
  EXPECT_NE(printed.find("--resume"), std::string::npos) << printed;
  EXPECT_TRUE(fs::exists(out / "actor.pt"));
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
  // A checkpoint's temporary left by a run killed while writing it (SIGKILL:
  // nothing could clean up) goes when the run resumes.
  const fs::path stale = out / ".checkpoint.bin.tmp.2147483646";
  std::ofstream(stale) << "half a checkpoint";
  // Resumed with a budget it has already reached, it finishes at once, exit 0.
  const Result again = run("train --config " + cfg + " --preset smoke --obstacles 10 --envs 2 --steps 1 "
                           "--no-plots --quiet --resume --out " + out.string());
  EXPECT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("interrupted"), std::string::npos) << again.output;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_NE(again.output.find("removed 1 temporary file(s) a killed run left"), std::string::npos) << again.output;
}


// A run folder has one trainer, and a finished run's actor (a shipped
// model's folder) is never overwritten by a new start.
TEST(Coadm, TrainRefusesABusyFolderAndOneHoldingAnActor) {
  const std::string cfg = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  const fs::path shipped = tmpdir("train_shipped");
  fs::create_directories(shipped);
  fs::copy_file(fs::path(COADM_SOURCE_DIR) / "models" / "coadm-multirotor-forest20" / "actor.pt", shipped / "actor.pt");
  const std::string before = read_all(shipped / "actor.pt");
  const Result r = run("train --config " + cfg + " --preset smoke --steps 200 --no-plots --quiet --out " +
                       shipped.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("holds a trained actor (actor.pt)"), std::string::npos) << r.output;
  EXPECT_EQ(read_all(shipped / "actor.pt"), before);
  EXPECT_FALSE(fs::exists(shipped / "train_log.csv"));

  const fs::path busy = tmpdir("train_busy");
  fs::create_directories(busy);
  const coadm::DirectoryLock held(busy, "training run");  // as a trainer running there holds it
  const Result b = run("train --config " + cfg + " --preset smoke --steps 200 --no-plots --quiet --out " +
                       busy.string());
  EXPECT_EQ(b.code, 2) << b.output;
  EXPECT_NE(b.output.find("is in use by another training run (pid " + std::to_string(::getpid()) + ")"),
            std::string::npos)
      << b.output;
}

// Ctrl-C reaches an experiment alone (its runs have their own process
// groups); it passes the stop on once, each run saves its checkpoint, and the
// experiment exits 130 with no run left behind.
TEST(Coadm, AnInterruptedExperimentStopsItsRunsAndExits130) {
  const fs::path out = tmpdir("experiment_interrupt");
  const std::string cfg = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  fs::create_directories(out);
  const fs::path log = out.string() + ".log";
  const pid_t pid =
      start_coadm({"experiment", "ablation", "--config", cfg, "--preset", "smoke", "--obstacles", "10", "--envs",
                   "2", "--steps", "100000000", "--minutes", "30", "--seeds", "1", "--parallel", "2", "--ablate",
                   "credit", "--no-plots", "--quiet", "--out", out.string()},
                  log);
  ASSERT_GE(pid, 0);
  const bool started = wait_until([&] {
    return lines_of(out / "full" / "seed-1" / "train_log.csv") >= 2 &&
           lines_of(out / "no-credit" / "seed-1" / "train_log.csv") >= 2;
  });
  ::kill(pid, SIGINT);  // the experiment only, as a terminal's Ctrl-C now reaches it
  const int status = wait_or_kill(pid);
  ASSERT_TRUE(started) << read_all(log);
  const std::string printed = read_all(log);
  ASSERT_NE(status, -1) << printed;
  ASSERT_TRUE(WIFEXITED(status)) << printed;
  EXPECT_EQ(WEXITSTATUS(status), 130) << printed;
  EXPECT_NE(printed.find("run the same command again to resume"), std::string::npos) << printed;
  for (const char* arm : {"full", "no-credit"}) {
    EXPECT_TRUE(fs::exists(out / arm / "seed-1" / "checkpoint.bin")) << arm;
    EXPECT_FALSE(fs::exists(out / arm / "seed-1" / "done")) << arm;
    EXPECT_NE(read_all(out / arm / "seed-1.log").find("interrupted: the run stopped at"), std::string::npos)
        << arm;
  }
  // No process still trains into the experiment's folder.
  for (const auto& p : fs::directory_iterator("/proc")) {
    const std::string cmdline = read_all(p.path() / "cmdline");
    EXPECT_EQ(cmdline.find(out.string()), std::string::npos) << p.path();
  }
}

// The ablation experiment end to end on the smoke budget: both arms train,
// the results are written, a second start finds them finished, another plan
// in the same directory and unknown parts are refused.
TEST(Coadm, ExperimentAblationTrainsEveryArmResumesAndRefusesAnotherPlan) {
  const fs::path out = tmpdir("experiment");
  const std::string cfg = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  const std::string base = "experiment ablation --config " + cfg +
                           " --preset smoke --obstacles 10 --envs 2 --seeds 1 --parallel 2 --no-plots --out " +
                           out.string();
  const Result r = run(base + " --ablate credit");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("decisions (100%)"), std::string::npos) << r.output;  // the progress line
  for (const char* arm : {"full", "no-credit"}) {
    EXPECT_TRUE(fs::exists(out / arm / "seed-1" / "actor.pt")) << arm;
    EXPECT_TRUE(fs::exists(out / arm / "seed-1" / "done")) << arm;
    // Each run kept its pools in its checkpoint (a resumed run goes on with
    // them: Train.SmokeRunWritesEverythingAndResumes), and the finished run's
    // checkpoint, nobody's to resume, is gone.
    std::ifstream log(out / arm / "seed-1.log");
    std::string cmd;
    std::getline(log, cmd);
    EXPECT_NE(cmd.find(" --save-replay"), std::string::npos) << cmd;
    EXPECT_TRUE(fs::exists(out / arm / "seed-1" / "run.json")) << arm;
    EXPECT_FALSE(fs::exists(out / arm / "seed-1" / "checkpoint.bin")) << arm;
  }
  std::ifstream runs(out / "runs.csv");
  std::string all((std::istreambuf_iterator<char>(runs)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("\nfull,,1,"), std::string::npos) << all;
  EXPECT_NE(all.find("\nno-credit,credit,1,"), std::string::npos) << all;
  const nlohmann::json run_json =
      nlohmann::json::parse(std::ifstream(out / "no-credit" / "seed-1" / "run.json"));
  EXPECT_EQ(run_json["ablated"], nlohmann::json::array({"credit"}));
  EXPECT_EQ(run_json["credit_weight"], 0.0);
  EXPECT_TRUE(fs::exists(out / "ablation.md"));
  // The identity holds the pools the preset leaves the file (smoke: 2,000 each),
  // which the file's hash alone does not say.
  const nlohmann::json ident = nlohmann::json::parse(std::ifstream(out / "experiment.json"));
  EXPECT_EQ(ident["pools"], nlohmann::json::array({2000, 2000})) << ident.dump();

  const Result again = run(base + " --ablate credit");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("2 of 2 runs finished already"), std::string::npos) << again.output;
  const Result other = run(base + " --ablate dual-pool");
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("another plan"), std::string::npos) << other.output;
  const Result bogus = run(base + " --ablate bogus");
  EXPECT_EQ(bogus.code, 2) << bogus.output;
  EXPECT_NE(bogus.output.find("'bogus'"), std::string::npos) << bogus.output;
  const Result train_bogus = run("train --config " + cfg + " --preset smoke --ablate nothing --out " +
                                 tmpdir("train_bogus").string());
  EXPECT_EQ(train_bogus.code, 2) << train_bogus.output;
  EXPECT_NE(train_bogus.output.find("'nothing'"), std::string::npos) << train_bogus.output;
}

// The learned baselines from the command line: --algo picks the shipped
// config, a config of another algorithm is refused, the actor joins the
// evaluation registry under its own name only.
TEST(Coadm, TrainABaselineByNameAndEvaluateItBesideCoadm) {
  const fs::path out = tmpdir("train_matd3");
  const Result r = run("train --algo matd3 --preset smoke --obstacles 10 --envs 2 --no-plots --quiet --out " +
                       out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("configs/train/matd3.yaml"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(out / "actor.pt"));
  const nlohmann::json run_json = nlohmann::json::parse(std::ifstream(out / "run.json"));
  EXPECT_EQ(run_json["algo"], "matd3");
  const std::string cfg = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  const Result mismatch = run("train --algo qmix --config " + cfg + " --preset smoke --out " + tmpdir("mm").string());
  EXPECT_EQ(mismatch.code, 2) << mismatch.output;
  EXPECT_NE(mismatch.output.find("--algo qmix"), std::string::npos) << mismatch.output;
  // Under its own name with METHOD=FILE, beside a classical planner; refused as coadm.
  const fs::path ev = tmpdir("eval_matd3");
  const Result e = run("eval --method matd3,apfcp --policy matd3=" + (out / "actor.pt").string() +
                       " --uav multirotor --obstacles 10 --episodes 1 --no-plots --out " + ev.string());
  ASSERT_EQ(e.code, 0) << e.output;
  std::ifstream rows(ev / "episodes.csv");
  std::string all((std::istreambuf_iterator<char>(rows)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("matd3,multirotor"), std::string::npos) << all;
  const Result wrong = run("eval --method coadm --policy " + (out / "actor.pt").string() +
                           " --uav multirotor --obstacles 10 --episodes 1 --no-plots --out " + tmpdir("wrong").string());
  EXPECT_EQ(wrong.code, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("trained by matd3"), std::string::npos) << wrong.output;
  const Result stray = run("eval --method apfcp --policy qmix=" + (out / "actor.pt").string() +
                           " --episodes 1 --no-plots --out " + tmpdir("stray").string());
  EXPECT_EQ(stray.code, 2) << stray.output;
  EXPECT_NE(stray.output.find("'qmix'"), std::string::npos) << stray.output;
}

// The paper experiment's whole pipeline on --quick (three UAVs, seconds per
// run): ten training runs, nine methods on both airframes, the report; a
// second start finds everything done; another plan is refused.
TEST(Coadm, ExperimentPaperQuickRunsThePipelineAndResumes) {
  const fs::path out = tmpdir("paper");
  const std::string base = "experiment paper --quick --minutes-per-run 0.05 --obstacles 10,50 --no-plots --out " +
                           out.string();
  const Result r = run(base);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("paper [1/2 train]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("paper [2/2 evaluate]"), std::string::npos) << r.output;
  for (const char* algo : {"coadm", "qmix", "ma2d3qn", "matd3", "maddpg"}) {
    for (const char* uav : {"multirotor", "fixedwing"}) {
      const fs::path d = out / "train" / (std::string(algo) + "-" + uav);
      EXPECT_TRUE(fs::exists(d / "done") && fs::exists(d / "actor.pt")) << d;
    }
  }
  auto lines = [](const fs::path& p) {
    std::ifstream in(p);
    std::vector<std::string> v;
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  };
  EXPECT_EQ(lines(out / "table5.csv").size(), 1u + 9 * 2);
  EXPECT_EQ(lines(out / "training.csv").size(), 1u + 5 * 2);
  EXPECT_EQ(lines(out / "gains.csv").size(), 1u + 8 * 2);
  EXPECT_EQ(lines(out / "eval" / "episodes.csv").size(), 1u + 9 * 2 * 2);
  std::ifstream md(out / "paper.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  // The paper's values sit beside the measurement (Table 5's COADM VSSIM, a text gain).
  for (const char* want : {"## Table 5", "0.130", "0.197", "## Gains", "+615.1%", "Quick run"}) {
    EXPECT_NE(report.find(want), std::string::npos) << want;
  }
  EXPECT_NE(report.find("## Where the measurement agrees with the paper and where it does not"), std::string::npos);
  // It opens with what each method was given, before any number; COADM had no planner.
  const size_t given = report.find("## What each method was given");
  ASSERT_NE(given, std::string::npos) << report;
  EXPECT_LT(given, report.find("## Table 5"));
  EXPECT_NE(report.find("| multirotor | coadm | none |"), std::string::npos) << report;
  // Read from each run's run.json: the shared curriculum, COADM's parts on for COADM only.
  EXPECT_NE(report.find("| multirotor | coadm | none | 0 to 20 over 300000 decisions | yes | yes | yes |"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("| multirotor | qmix | none | 0 to 20 over 300000 decisions | no | no | no |"),
            std::string::npos)
      << report;
  // The world decisions every method flew in, by airframe.
  EXPECT_NE(report.find("multirotor: walls at |y| = 17.8 m, trees to the flight area's top (flown around, never over)."),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("fixedwing: walls at |y| = 74.0 m, trees to the flight area's top"), std::string::npos)
      << report;
  // Comparisons in words come from pairs: with 1 episode per count there are
  // never 10, so nothing is said to agree.
  EXPECT_NE(report.find("## COADM paired with each method, per obstacle count"), std::string::npos);
  EXPECT_EQ(report.find("agrees with the paper:"), std::string::npos) << report;
  EXPECT_NE(report.find("multirotor, 50 obstacles** (VSSIM paired"), std::string::npos) << report;
  const Result again = run(base);
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("10 of 10 runs finished already"), std::string::npos) << again.output;
  const Result other = run("experiment paper --quick --minutes-per-run 0.1 --no-plots --out " + out.string());
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("another plan"), std::string::npos) << other.output;
}
