// `coadm launch`: a whole distributed run on this machine, for trying the
// end-edge-cloud split and for its tests. It starts a private redis-server
// (127.0.0.1, a free port, ACL users coadm-cloud and coadm-edge with
// generated passwords, the default user off, no persistence (redis.hpp),
// everything in a private temporary directory), one `coadm cloud` and K
// `coadm edge` processes (this program, `self`), and supervises them: a child
// killed by a signal is started again (the cloud with --resume; redis-server
// empty, which the cloud and edges fill again), a child that fails with an
// error stops the run. Ctrl-C (or SIGTERM) stops the cloud first (checkpoint,
// final actor), then the edges, then redis-server, and removes the temporary
// directory. OUT/launch.json names the processes.
#pragma once

#include <string>
#include <vector>

namespace coadm::edgecloud {

struct LaunchPlan {
  int edges = 2, worlds = 4, threads = 1;  // edge processes, worlds and stepping threads per edge
  std::string out;                         // run directory (the cloud's --out)
  std::string run;                         // run name on the broker (empty: the name of out)
  std::string redis = "redis-server";      // the redis-server program
  bool no_restart = false;                 // a child killed by a signal is not started again
  std::vector<std::string> cloud_args;     // passed on to `coadm cloud` (options of coadm train)
  std::string self;                        // the coadm program the children run
};

// Runs the plan to its end; throws UserError when a child fails or the
// broker does not start.
void launch(const LaunchPlan& plan);

}  // namespace coadm::edgecloud
