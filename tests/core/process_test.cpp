#include "core/process.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include "core/error.hpp"
#include "core/files.hpp"

namespace coadm {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

class Process : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("coadm_process_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    ensure_directory(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Process, ArgumentsReachTheChildAsTheyAreNeverThroughAShell) {
  // A shell would run the touch: the quote ends the word, the semicolon
  // starts a command.
  const fs::path injected = dir_ / "injected";
  const std::string hostile = "a'; touch " + injected.string() + "; echo '";
  const fs::path out = dir_ / "out.txt";
  ChildOptions o;
  o.output = out.string();
  const ExitStatus s = run_child({"/bin/echo", hostile, "$HOME", "*"}, o);
  EXPECT_TRUE(s.ok()) << s.describe();
  EXPECT_EQ(read_file(out), hostile + " $HOME *\n");
  EXPECT_FALSE(fs::exists(injected));
}

TEST_F(Process, ExitCodesAndSignalsAreReportedAsSuch) {
  const ExitStatus f = run_child({"/bin/false"});
  EXPECT_TRUE(f.exited);
  EXPECT_EQ(f.code, 1);
  EXPECT_FALSE(f.ok());
  EXPECT_EQ(f.describe(), "exited with code 1");
  const ExitStatus k = run_child({"/bin/sh", "-c", "kill -TERM $$"});
  EXPECT_FALSE(k.exited);
  EXPECT_EQ(k.signal, SIGTERM);
  EXPECT_EQ(k.describe(), "killed by signal 15");
  // A child reaped elsewhere: no status to report, and no made-up signal.
  EXPECT_EQ(ExitStatus{}.describe(), "ended, its status unknown (reaped elsewhere)");
}

TEST_F(Process, AProgramThatCannotStartIsAUserErrorNamingIt) {
  const std::string missing = (dir_ / "no-such-program").string();
  try {
    spawn_child({missing});
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  // Without search_path a bare name is not looked up; with it, it is.
  EXPECT_THROW(spawn_child({"true"}), UserError);
  ChildOptions o;
  o.search_path = true;
  EXPECT_TRUE(run_child({"true"}, o).ok());
  EXPECT_THROW(spawn_child({}), UserError);
  // An output file that cannot be opened is named.
  ChildOptions bad;
  bad.output = (dir_ / "missing-dir" / "log").string();
  EXPECT_THROW(spawn_child({"/bin/true"}, bad), UserError);
}

TEST_F(Process, PollWaitAndStop) {
  const pid_t pid = spawn_child({"/bin/sleep", "30"});
  EXPECT_FALSE(poll_child(pid).has_value());
  EXPECT_FALSE(wait_child(pid, milliseconds(50)).has_value());
  const ExitStatus s = stop_child(pid, SIGTERM, milliseconds(5000));
  EXPECT_FALSE(s.exited);
  EXPECT_EQ(s.signal, SIGTERM);
  // A child that ignores the polite signal is killed after the grace period.
  const pid_t stubborn = spawn_child({"/bin/sh", "-c", "trap '' TERM; sleep 30"});
  std::this_thread::sleep_for(milliseconds(200));  // the trap is set
  const ExitStatus k = stop_child(stubborn, SIGTERM, milliseconds(300));
  EXPECT_EQ(k.signal, SIGKILL);
}

TEST_F(Process, OwnGroupPutsTheChildInANewProcessGroup) {
  ChildOptions o;
  o.own_group = true;
  o.output = (dir_ / "pgid").string();
  EXPECT_TRUE(run_child({"/bin/sh", "-c", "cut -d' ' -f5 /proc/$$/stat; echo $$"}, o).ok());
  const std::string text = read_file(dir_ / "pgid");
  const auto nl = text.find('\n');
  ASSERT_NE(nl, std::string::npos) << text;
  // Its group is its own pid, not ours.
  EXPECT_EQ(text.substr(0, nl), text.substr(nl + 1, text.size() - nl - 2));
  EXPECT_NE(text.substr(0, nl), std::to_string(::getpgrp()));
}

TEST(StopSignals, BothSignalsSetTheFlagThenTheDefaultIsBack) {
  for (int sig : {SIGINT, SIGTERM}) {
    const StopSignals stop;
    EXPECT_FALSE(stop.requested());
    ASSERT_EQ(::raise(sig), 0);
    EXPECT_TRUE(stop.requested());
    EXPECT_EQ(stop.signal(), sig);
    // The handler gave the signal its default action back: a second one ends the process.
    struct sigaction now {};
    ::sigaction(sig, nullptr, &now);
    EXPECT_EQ(now.sa_handler, SIG_DFL);
  }
  // One at a time.
  const StopSignals a;
  EXPECT_THROW(StopSignals b, InternalError);
}

TEST(StopSignals, ASecondSignalEndsTheProcess) {
  EXPECT_EXIT(
      {
        const StopSignals stop;
        ::raise(SIGINT);
        if (stop.requested()) ::raise(SIGTERM);
        std::exit(0);
      },
      ::testing::KilledBySignal(SIGTERM), "");
}

}  // namespace coadm
