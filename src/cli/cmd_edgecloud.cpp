// coadm cloud and coadm edge: the two roles of a distributed training run
// through a Redis broker (DESIGN.md section 6; src/edgecloud/redis_transport.hpp).
#include <fmt/format.h>
#include <malloc.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli/commands.hpp"
#include "cli/train_options.hpp"
#include "core/error.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "core/progress.hpp"
#include "edgecloud/collector.hpp"
#include "edgecloud/redis_transport.hpp"
#include "eval/registry.hpp"
#include "rl/predict/record.hpp"

namespace coadm::cli {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct BrokerOptions {
  std::string url, password_file, run;
  void add_to(CLI::App* cmd) {
    cmd->add_option("--broker", url, "Redis broker, redis://[USER@]HOST:PORT")->required();
    cmd->add_option("--password-file", password_file,
                    "file whose first line is USER's password (mode 0600; also $COADM_BROKER_PASSWORD_FILE)");
    cmd->add_option("--run", run, "run name (the broker's keys coadm:RUN:*)")->required();
  }
  edgecloud::BrokerAddress resolve() const {
    edgecloud::BrokerAddress a = edgecloud::BrokerAddress::parse(url);
    std::string file = password_file;
    if (file.empty()) {
      if (const char* env = std::getenv("COADM_BROKER_PASSWORD_FILE")) file = env;
    }
    if (!file.empty()) a.password = edgecloud::read_password_file(file);
    edgecloud::check_broker_security(a);
    edgecloud::RunKeys::of(run);  // validates the name
    return a;
  }
};

std::string hostname() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "edge";
  return buf;
}

}  // namespace

void add_cloud_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  auto b = std::make_shared<BrokerOptions>();
  auto maxlen = std::make_shared<size_t>(256);
  auto backlog = std::make_shared<size_t>(4);
  CLI::App* cmd = app.add_subcommand(
      "cloud",
      "the learner of a distributed run: reads the edges' experience from a Redis broker, trains, "
      "publishes actors (the options of train, plus the broker)");
  b->add_to(cmd);
  cmd->add_option("--stream-maxlen", *maxlen, "experience messages the broker keeps (XADD MAXLEN ~)")
      ->check(CLI::Range(size_t{1}, size_t{1} << 24))
      ->capture_default_str();
  cmd->add_option("--backlog-limit", *backlog, "an edge pauses while this many of its experience messages wait unread")
      ->check(CLI::Range(size_t{1}, size_t{1} << 24))
      ->capture_default_str();
  add_train_options(cmd, o);
  cmd->callback([o, b, maxlen, backlog] {
    const edgecloud::BrokerAddress address = b->resolve();
    edgecloud::TrainRun run = make_train_run(*o, fmt::format("coadm cloud --run {}", b->run), "runs/" + b->run);
    const rl::SequenceLayout layout = edgecloud::sequence_layout(run.cfg, run.world);
    edgecloud::RunSpec spec;
    spec.run = b->run;
    spec.algo = run.cfg.algo;
    spec.uav = run.cfg.airframe;
    if (sim::is_yaml_path(spec.uav)) {
      spec.uav = read_file(spec.uav);
      spec.uav_is_yaml = true;
    }
    spec.scenario = run.cfg.scenario;
    if (sim::is_yaml_path(spec.scenario)) {
      spec.scenario = read_file(spec.scenario);
      spec.scenario_is_yaml = true;
    }
    spec.obstacles = o->obstacles;
    spec.seed = run.cfg.seed;
    spec.collection = edgecloud::collection_config(run.cfg);
    spec.expert = run.cfg.expert;
    spec.item_size = layout.size();
    spec.key_dim = layout.key_dim();
    spec.n_uav = layout.n;
    spec.obs_dim = layout.obs_dim;
    spec.stream_maxlen = *maxlen;
    spec.backlog_limit = *backlog;
    edgecloud::CloudLink::Options lo;
    lo.broker = address;
    lo.run = b->run;
    lo.shape.run = b->run;
    lo.shape.item_size = layout.size();
    lo.shape.key_dim = layout.key_dim();
    lo.shape.n_uav = layout.n;
    lo.shape.length = layout.length;
    lo.shape.max_env_steps = int64_t{4096} * spec.collection.chunk_steps;  // coadm edge's --worlds at most 4096
    lo.shape.layout = layout;
    lo.shape.reward_bound = edgecloud::reward_bound(run.world.reward, layout.n);
    lo.shape.graph_nodes =
        run.cfg.predictor ? rl::predict::graph_shape(run.world, run.cfg.predictor_window).nodes() : 0;
    lo.resume = o->resume;
    lo.stream_maxlen = *maxlen;
    edgecloud::CloudLink link(lo);
    run.source = &link;
    run.publisher = &link;
    const StopSignals stop;
    fmt::print("cloud: {} from {} on the {}, run {} at {} -> {}\n", run.cfg.algo, train_config_path(*o),
               sim::to_string(run.world.airframe.type), b->run, address.url(), run.out_dir);
    std::fflush(stdout);
    link.start(spec, stop.flag());
    const edgecloud::TrainSummary s = edgecloud::train(run, stop.flag());
    if (!link.flush(std::chrono::seconds(10))) {
      fmt::print(stderr, "cloud: the broker is away; the final actor was not published (edges stop by "
                         "themselves only with --minutes or Ctrl-C)\n");
    }
    const edgecloud::CloudLink::Counters& c = link.counters();
    nlohmann::json refused;
    for (int r = 0; r < edgecloud::kNumRefusals; ++r) {
      refused[edgecloud::to_string(static_cast<edgecloud::Refusal>(r))] = c.refused[static_cast<size_t>(r)];
    }
    const nlohmann::json broker = {{"broker", address.url()}, {"run", b->run},
                                   {"accepted", c.accepted}, {"redelivered", c.redelivered},
                                   {"missing", c.missing}, {"acknowledged", c.acked}, {"duplicates", c.duplicates},
                                   {"reconnects", c.reconnects}, {"refused", refused}};
    write_text_atomic(fs::path(run.out_dir) / "broker.json", broker.dump(2) + "\n");
    fmt::print("trained {} world decisions, {} episodes, {} updates in {:.0f} s; experience messages: {} "
               "accepted ({} pending from an earlier session), {} refused, {} reconnects\n",
               s.env_steps, s.episodes, s.updates, s.wall_s, c.accepted, c.redelivered, c.refused_total(),
               c.reconnects);
    fmt::print("actor: {}\ncheckpoint: {}\nlogs: {}/train_log.csv, {}/edges.csv, {}/broker.json\n", s.actor_path,
               s.checkpoint_path, run.out_dir, run.out_dir, run.out_dir);
  });
}

void add_edge_command(CLI::App& app) {
  struct EdgeOptions {
    BrokerOptions broker;
    std::string id;
    int worlds = 8, threads = 2;
    size_t buffer = 32;
    double minutes = 0;
    bool quiet = false;
    uint64_t seed = 0;
  };
  auto o = std::make_shared<EdgeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "edge",
      "a collector of a distributed run: flies M worlds with the newest actor from the broker and "
      "streams their experience to the cloud");
  o->broker.add_to(cmd);
  cmd->add_option("--worlds", o->worlds, "vectorized worlds on this edge")->check(CLI::Range(1, 4096))->capture_default_str();
  cmd->add_option("--threads", o->threads, "world-stepping threads")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--id", o->id, "edge id (default HOST-PID)");
  cmd->add_option("--buffer", o->buffer, "experience messages held while the broker is away (then the oldest is dropped)")
      ->check(CLI::Range(size_t{1}, size_t{1} << 20))
      ->capture_default_str();
  cmd->add_option("--minutes", o->minutes, "stop after this many minutes (0: when the run ends or on Ctrl-C)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--seed", o->seed, "scenario seed base (default: from the run's seed and the edge id)")
      ->check(seed_check());
  cmd->add_flag("--quiet", o->quiet, "no progress line");
  cmd->callback([o] {
    const edgecloud::BrokerAddress address = o->broker.resolve();
    const std::string run_name = o->broker.run;
    const std::string id = o->id.empty() ? fmt::format("{}-{}", hostname(), ::getpid()) : o->id;
    if (!edgecloud::valid_edge_id(id)) {
      throw UserError(fmt::format("{} '{}': an edge id is 1 to {} letters, digits, '_', '.' or '-'",
                                  o->id.empty() ? "the default edge id (HOST-PID)" : "--id", id.substr(0, 80),
                                  edgecloud::kMaxEdgeIdChars));
    }
    const StopSignals stop;
    // Experience messages are hundreds of kB: keep them on the heap rather
    // than in fresh mmaps (page faults on every copy otherwise), as the trainer does.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    const edgecloud::RunKeys keys = edgecloud::RunKeys::of(run_name);

    // The run's spec, once the cloud has published it.
    edgecloud::RunSpec spec;
    {
      edgecloud::Redis redis(address);
      edgecloud::Backoff backoff;
      bool said = false;
      while (true) {
        if (stop.requested()) return;
        try {
          edgecloud::Reply r = redis.checked({"GET", keys.spec});
          if (!r.is_nil()) {
            spec = edgecloud::decode_spec(r.str(), run_name);
            break;
          }
          if (!said) fmt::print(stderr, "edge {}: waiting for the cloud to publish run {}\n", id, run_name);
          said = true;
          std::this_thread::sleep_for(std::chrono::milliseconds(500));
        } catch (const edgecloud::BrokerError& e) {
          if (!said) fmt::print(stderr, "edge {}: broker not reachable ({}); retrying\n", id, e.what());
          said = true;
          backoff.failed();
          std::this_thread::sleep_for(std::chrono::milliseconds(backoff.delay_ms()));
        }
      }
    }
    // The world: names as they are, YAML texts through private files.
    std::string tmpl = (fs::temp_directory_path() / "coadm-edge-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw UserError("edge: cannot create a temporary directory");
    const fs::path tmp = tmpl;
    auto materialize = [&](const std::string& text, bool yaml, const char* name) {
      if (!yaml) return text;
      const fs::path p = tmp / name;
      write_text_atomic(p, text);
      return p.string();
    };
    sim::WorldConfig world;
    try {
      world = sim::resolve_world_config(materialize(spec.uav, spec.uav_is_yaml, "airframe.yaml"),
                                        materialize(spec.scenario, spec.scenario_is_yaml, "scenario.yaml"),
                                        spec.obstacles);
    } catch (...) {
      fs::remove_all(tmp);
      throw;
    }
    fs::remove_all(tmp);

    edgecloud::CollectorConfig cc = edgecloud::for_worlds(spec.collection, o->worlds, 0);
    cc.threads = o->threads;
    cc.follow_learner_clock = true;
    cc.seed = o->seed != 0 ? o->seed
                           : spec.seed * 1000003ull + std::hash<std::string>{}(id) +
                                 static_cast<uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
    if (spec.expert != "none") {
      const eval::MethodRegistry& registry = eval::methods();
      registry.find(spec.expert);
      eval::MethodArgs args;
      args.airframe = world.airframe.type;
      cc.make_expert = [&registry, name = spec.expert, args] { return registry.make(name, args); };
    }
    edgecloud::EdgeLink::Options lo;
    lo.broker = address;
    lo.run = run_name;
    lo.edge = id;
    lo.buffer_messages = o->buffer;
    lo.stream_maxlen = spec.stream_maxlen;
    lo.backlog_limit = spec.backlog_limit;
    lo.worlds = o->worlds;
    lo.interrupt = stop.flag();
    edgecloud::EdgeLink link(lo);
    edgecloud::Collector collector(world, cc, link, link);
    if (collector.layout().size() != spec.item_size || collector.layout().key_dim() != spec.key_dim) {
      throw UserError(fmt::format("edge {}: this edge's items ({} floats, {} keys) differ from run {}'s ({}, {}): "
                                  "another coadm version or scenario files",
                                  id, collector.layout().size(), collector.layout().key_dim(), run_name,
                                  spec.item_size, spec.key_dim));
    }
    fmt::print("edge {}: run {} ({}, {} worlds of {} UAVs) at {}\n", id, run_name, spec.algo, o->worlds,
               collector.layout().n, address.url());
    std::fflush(stdout);
    const auto start = Clock::now();
    auto last_report = start;
    int64_t report_steps = 0;
    Progress progress(fmt::format("edge {}", id), static_cast<uint64_t>(std::max(1.0, o->minutes * 60)), "s",
                      o->quiet ? nullptr : stderr);
    std::string why = "interrupted";
    double paused_s = 0;
    while (!stop.requested()) {
      if (link.backlogged() && !collector.finished()) {
        // The cloud has enough unread: wait for it rather than collect experience the stream would trim.
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        paused_s += 0.01;
        if (Clock::now() - last_report < std::chrono::seconds(1)) continue;
      } else if (!collector.step()) {
        why = collector.finished() ? "the cloud finished the run" : "stopped";
        break;
      }
      const auto now = Clock::now();
      const double elapsed = std::chrono::duration<double>(now - start).count();
      if (now - last_report >= std::chrono::seconds(1)) {
        const int64_t decisions = collector.steps() * o->worlds;
        const double rate = static_cast<double>(decisions - report_steps) /
                            std::chrono::duration<double>(now - last_report).count();
        link.report(decisions, rate, collector.policy_version());
        const edgecloud::EdgeLink::Counters c = link.counters();
        progress.update(static_cast<uint64_t>(elapsed),
                        fmt::format("steps {} ({:.0f}/s)  actor v{}  sent {}  buffered {}  dropped {}  paused {:.0f} s{}",
                                    decisions, rate, collector.policy_version(), c.sent, c.buffered, c.dropped,
                                    paused_s, c.connected ? "" : "  (broker away)"));
        last_report = now;
        report_steps = decisions;
      }
      if (o->minutes > 0 && elapsed >= o->minutes * 60) {
        why = "time budget";
        break;
      }
    }
    link.close();
    const edgecloud::EdgeLink::Counters c = link.counters();
    const std::string summary =
        fmt::format("{}: {} world decisions, {} messages sent, {} dropped, {} reconnects, paused {:.0f} s for the cloud",
                    why, collector.steps() * o->worlds, c.sent, c.dropped, c.reconnects, paused_s);
    progress.finish(summary);
    if (o->quiet) fmt::print("edge {}: {}\n", id, summary);
  });
}

}  // namespace coadm::cli
