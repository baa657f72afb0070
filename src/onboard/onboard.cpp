// The onboard decision module behind include/coadm/onboard.h: one loaded
// actor (rl::ActorModel, Eigen and plain C++, no libtorch) per handle, every
// entry point checks its arguments before it touches anything and turns
// every exception into a status code and a message.
//
// Recurrent state (caller-owned, info.state_size floats):
//   [0, H)                     the GRU's hidden state
// and, for an actor that reads the predictor's embedding, the window of the
// last T graph frames, oldest first (zeroed slots before the first T
// decisions: the empty frames rl/predict/graph.hpp's write_window pads with):
//   [H, H + T N F)             node features, T x N x F
//   [.., + T N N)              normalized adjacency, T x N x N
//   [.., + T N)                presence mask, T x N
// so a decision is: shift each window one frame, append the new frame, run
// the predictor over the window (PredictorModel::forward, as WindowBatch
// does for ActorPolicy), append the self node's embedding to the
// observation, ActorModel::act. Everything a decision uses is sized at open
// (warm_up runs one decision on zeros), so a decision allocates nothing.
#include "coadm/onboard.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "rl/actor_model.hpp"

struct coadm_onboard {
  coadm::rl::ActorModel model;
  coadm_onboard_info info{};
  // Embedding actors: where the windows start in the state, and scratch.
  size_t x_at = 0, adj_at = 0, mask_at = 0;
  size_t frame_x = 0, frame_adj = 0, frame_mask = 0;  // floats of one frame
  std::vector<float> input;                           // observation + embedding
  std::vector<float> prediction;  // N x kTargetSize (unused output of the predictor)
  std::vector<float> embedding;   // N x L
  std::string error;
};

namespace {

using coadm::rl::ActorModel;

// Thrown by the argument checks: a status code with its message.
struct Refusal {
  int status;
  std::string message;
};

void refuse_unless(bool ok, int status, const char* what) {
  if (!ok) throw Refusal{status, what};
}

void check_length(size_t got, size_t want, const char* what) {
  if (got != want) {
    throw Refusal{COADM_ONBOARD_E_ARGUMENT, std::string(what) + " has " + std::to_string(got) +
                                                " floats, this actor needs " +
                                                std::to_string(want)};
  }
}

void check_finite(const float* v, size_t n, const char* what) {
  for (size_t k = 0; k < n; ++k) {
    if (!std::isfinite(v[k])) {
      throw Refusal{COADM_ONBOARD_E_ARGUMENT,
                    std::string(what) + "[" + std::to_string(k) + "] is not finite"};
    }
  }
}

void copy_cut(char* dst, size_t size, const std::string& src) {
  if (dst == nullptr || size == 0) return;
  const size_t n = std::min(size - 1, src.size());
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

// Runs body, turning every failure into a status and the handle's message.
template <class Body>
int guarded(coadm_onboard* m, Body&& body) {
  if (m == nullptr) return COADM_ONBOARD_E_ARGUMENT;
  int status = COADM_ONBOARD_E_INTERNAL;
  try {
    body();
    return COADM_ONBOARD_OK;
  } catch (const Refusal& r) {
    status = r.status;
    try {
      m->error = r.message;
    } catch (...) {
    }
  } catch (const std::bad_alloc&) {
    try {
      m->error = "out of memory";
    } catch (...) {
    }
  } catch (const std::exception& e) {
    try {
      m->error = std::string("internal error: ") + e.what();
    } catch (...) {
    }
  } catch (...) {
    try {
      m->error = "internal error";
    } catch (...) {
    }
  }
  return status;
}

// The checks both decide entry points share (everything but the frame).
void check_decision(const coadm_onboard& m, int agent, const float* obs, size_t obs_len,
                    const float* state, size_t state_len, const float* action, size_t action_len) {
  refuse_unless(obs != nullptr, COADM_ONBOARD_E_ARGUMENT, "obs is NULL");
  refuse_unless(state != nullptr, COADM_ONBOARD_E_ARGUMENT, "state is NULL");
  refuse_unless(action != nullptr, COADM_ONBOARD_E_ARGUMENT, "action is NULL");
  if (agent < 0 || agent >= m.info.n_agents) {
    throw Refusal{COADM_ONBOARD_E_ARGUMENT, "agent id " + std::to_string(agent) +
                                                " is outside 0.." +
                                                std::to_string(m.info.n_agents - 1) +
                                                " (the swarm this actor was trained for)"};
  }
  check_length(obs_len, static_cast<size_t>(m.info.obs_dim), "obs");
  check_length(state_len, static_cast<size_t>(m.info.state_size), "state");
  check_length(action_len, static_cast<size_t>(m.info.action_dim), "action");
  check_finite(obs, obs_len, "obs");
}

// Shifts a window of frames (oldest first) one frame and appends `frame`.
void push_frame(float* window, size_t frames, const float* frame, size_t frame_floats) {
  std::memmove(window, window + frame_floats, (frames - 1) * frame_floats * sizeof(float));
  std::memcpy(window + (frames - 1) * frame_floats, frame, frame_floats * sizeof(float));
}

// A decision of an actor without graph input (arguments checked).
void decide_plain(coadm_onboard& m, int agent, const float* obs, float* state, float* action) {
  m.model.act(std::span<const float>(obs, static_cast<size_t>(m.info.obs_dim)),
              std::span<const int>(&agent, 1),
              std::span<float>(state, static_cast<size_t>(m.info.state_size)),
              std::span<float>(action, COADM_ONBOARD_ACTION_DIM), nullptr);
}

// A decision of an actor that reads the embedding (arguments checked).
void decide_with_graph(coadm_onboard& m, int agent, const float* obs,
                       const coadm_onboard_graph_frame& frame, float* state, float* action) {
  // This decision's frame joins the UAV's window; the predictor's self
  // node embedding completes the actor's input (as ActorPolicy::act).
  const coadm::rl::ActorPredictor& p = *m.model.predictor;
  const size_t T = static_cast<size_t>(m.info.graph_window);
  push_frame(state + m.x_at, T, frame.x, m.frame_x);
  push_frame(state + m.adj_at, T, frame.adj, m.frame_adj);
  push_frame(state + m.mask_at, T, frame.mask, m.frame_mask);
  p.model.forward(std::span<const float>(state + m.x_at, T * m.frame_x),
                  std::span<const float>(state + m.adj_at, T * m.frame_adj),
                  std::span<const float>(state + m.mask_at, T * m.frame_mask), m.prediction,
                  m.embedding);
  const size_t W = static_cast<size_t>(m.info.obs_dim),
               L = static_cast<size_t>(m.info.embedding_dim);
  std::copy(obs, obs + W, m.input.begin());
  std::copy_n(m.embedding.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(agent) * L), L,
              m.input.begin() + static_cast<std::ptrdiff_t>(W));
  m.model.act(m.input, std::span<const int>(&agent, 1),
              std::span<float>(state, static_cast<size_t>(m.info.hidden)),
              std::span<float>(action, COADM_ONBOARD_ACTION_DIM), nullptr);
}

// One decision on zeros sizes every scratch buffer of the handle, so later
// decisions allocate nothing and cannot run out of memory half-way.
void warm_up(coadm_onboard& m) {
  std::vector<float> obs(static_cast<size_t>(m.info.obs_dim), 0.0f),
      state(static_cast<size_t>(m.info.state_size), 0.0f), action(COADM_ONBOARD_ACTION_DIM);
  if (m.info.embedding_dim == 0) {
    decide_plain(m, 0, obs.data(), state.data(), action.data());
    return;
  }
  const std::vector<float> x(m.frame_x, 0.0f), adj(m.frame_adj, 0.0f), mask(m.frame_mask, 0.0f);
  const coadm_onboard_graph_frame frame{x.data(),   x.size(),    adj.data(),
                                        adj.size(), mask.data(), mask.size()};
  decide_with_graph(m, 0, obs.data(), frame, state.data(), action.data());
}

}  // namespace

extern "C" {

int coadm_onboard_abi_version(void) {
  return COADM_ONBOARD_ABI_VERSION;
}

const char* coadm_onboard_status_name(int status) {
  switch (status) {
    case COADM_ONBOARD_OK:
      return "ok";
    case COADM_ONBOARD_E_ARGUMENT:
      return "argument";
    case COADM_ONBOARD_E_FILE:
      return "file";
    case COADM_ONBOARD_E_GRAPH:
      return "graph";
    case COADM_ONBOARD_E_INTERNAL:
      return "internal";
    default:
      return "unknown";
  }
}

int coadm_onboard_open(const char* path, coadm_onboard** out, char* error, size_t error_size) {
  copy_cut(error, error_size, "");
  if (out == nullptr) {
    copy_cut(error, error_size, "coadm_onboard_open: out is NULL");
    return COADM_ONBOARD_E_ARGUMENT;
  }
  *out = nullptr;
  if (path == nullptr) {
    copy_cut(error, error_size, "coadm_onboard_open: path is NULL");
    return COADM_ONBOARD_E_ARGUMENT;
  }
  coadm_onboard* m = nullptr;
  try {
    m = new coadm_onboard{};
    m->model = ActorModel::load(path);
    const coadm::rl::ActorShape& s = m->model.shape();
    coadm_onboard_info& i = m->info;
    i.obs_dim = m->model.world_obs_dim();
    i.action_dim = s.action_dim;
    i.hidden = s.hidden;
    i.state_size = s.hidden;
    i.n_agents = s.n_agents;
    i.q_actions = s.q_actions;
    i.version = m->model.version;
    if (m->model.airframe.size() >= sizeof i.airframe) {
      throw coadm::UserError(std::string(path) + ": unknown airframe '" + m->model.airframe + "'");
    }
    copy_cut(i.airframe, sizeof i.airframe, m->model.airframe);
    copy_cut(i.algo, sizeof i.algo, m->model.algo);
    if (i.action_dim != COADM_ONBOARD_ACTION_DIM) {
      throw coadm::UserError(std::string(path) + ": actions of " + std::to_string(i.action_dim) +
                             " floats, the onboard module flies " +
                             std::to_string(COADM_ONBOARD_ACTION_DIM));
    }
    if (m->model.predictor && m->model.predictor->embedding) {
      // The window of graph frames travels in the state, after the GRU's.
      const coadm::rl::ActorPredictor& p = *m->model.predictor;
      const coadm::rl::predict::GraphShape& g = p.model.shape().graph;
      i.embedding_dim = p.embedding_dim();
      i.graph_uavs = g.uavs;
      i.graph_obstacles = g.obstacles;
      i.graph_nodes = g.nodes();
      i.graph_features = coadm::rl::predict::NodeFeature::kSize;
      i.graph_window = g.window;
      i.graph_position_m = p.scale.position_m;
      i.graph_speed_mps = p.scale.speed_mps;
      i.graph_accel_mps2 = p.scale.accel_mps2;
      i.graph_rate_rps = p.scale.rate_rps;
      i.graph_edge_range_m = p.scale.edge_range_m;
      i.graph_decision_dt_s = p.scale.decision_dt_s;
      const size_t N = static_cast<size_t>(g.nodes()), T = static_cast<size_t>(g.window);
      m->frame_x = g.frame_floats();
      m->frame_adj = N * N;
      m->frame_mask = N;
      m->x_at = static_cast<size_t>(s.hidden);
      m->adj_at = m->x_at + T * m->frame_x;
      m->mask_at = m->adj_at + T * m->frame_adj;
      i.state_size = static_cast<int>(m->mask_at + T * m->frame_mask);
      m->input.resize(static_cast<size_t>(s.obs_dim));
      m->prediction.resize(N * coadm::rl::predict::kTargetSize);
      m->embedding.resize(N * static_cast<size_t>(p.model.shape().lstm_hidden));
    }
    warm_up(*m);
    *out = m;
    return COADM_ONBOARD_OK;
  } catch (const coadm::UserError& e) {
    delete m;
    copy_cut(error, error_size, e.what());
    return COADM_ONBOARD_E_FILE;
  } catch (const std::bad_alloc&) {
    delete m;
    copy_cut(error, error_size, std::string(path) + ": out of memory loading the actor");
    return COADM_ONBOARD_E_INTERNAL;
  } catch (const std::exception& e) {
    delete m;
    copy_cut(error, error_size, std::string(path) + ": internal error: " + e.what());
    return COADM_ONBOARD_E_INTERNAL;
  } catch (...) {
    delete m;
    copy_cut(error, error_size, std::string(path) + ": internal error");
    return COADM_ONBOARD_E_INTERNAL;
  }
}

void coadm_onboard_close(coadm_onboard* module) {
  delete module;
}

int coadm_onboard_get_info(const coadm_onboard* module, coadm_onboard_info* info) {
  auto* m = const_cast<coadm_onboard*>(module);  // only its error message changes
  return guarded(m, [&] {
    refuse_unless(info != nullptr, COADM_ONBOARD_E_ARGUMENT, "info is NULL");
    *info = m->info;
  });
}

int coadm_onboard_reset(coadm_onboard* module, float* state, size_t state_len) {
  return guarded(module, [&] {
    refuse_unless(state != nullptr, COADM_ONBOARD_E_ARGUMENT, "state is NULL");
    check_length(state_len, static_cast<size_t>(module->info.state_size), "state");
    std::fill(state, state + state_len, 0.0f);
  });
}

int coadm_onboard_decide(coadm_onboard* module, int agent, const float* obs, size_t obs_len,
                         float* state, size_t state_len, float* action, size_t action_len) {
  return guarded(module, [&] {
    coadm_onboard& m = *module;
    if (m.info.embedding_dim > 0) {
      throw Refusal{COADM_ONBOARD_E_GRAPH,
                    "this actor reads the prediction network's embedding: decide with "
                    "coadm_onboard_decide_graph and the UAV's graph frame"};
    }
    check_decision(m, agent, obs, obs_len, state, state_len, action, action_len);
    decide_plain(m, agent, obs, state, action);
  });
}

int coadm_onboard_decide_graph(coadm_onboard* module, int agent, const float* obs, size_t obs_len,
                               const coadm_onboard_graph_frame* frame, float* state,
                               size_t state_len, float* action, size_t action_len) {
  return guarded(module, [&] {
    coadm_onboard& m = *module;
    if (m.info.embedding_dim == 0) {
      throw Refusal{COADM_ONBOARD_E_GRAPH,
                    "this actor reads no graph embedding: decide with coadm_onboard_decide"};
    }
    check_decision(m, agent, obs, obs_len, state, state_len, action, action_len);
    refuse_unless(frame != nullptr, COADM_ONBOARD_E_ARGUMENT, "frame is NULL");
    refuse_unless(frame->x != nullptr && frame->adj != nullptr && frame->mask != nullptr,
                  COADM_ONBOARD_E_ARGUMENT, "frame has a NULL x, adj or mask");
    check_length(frame->x_len, m.frame_x, "frame x");
    check_length(frame->adj_len, m.frame_adj, "frame adj");
    check_length(frame->mask_len, m.frame_mask, "frame mask");
    check_finite(frame->x, frame->x_len, "frame x");
    check_finite(frame->adj, frame->adj_len, "frame adj");
    check_finite(frame->mask, frame->mask_len, "frame mask");
    decide_with_graph(m, agent, obs, *frame, state, action);
  });
}

const char* coadm_onboard_last_error(const coadm_onboard* module) {
  return module == nullptr ? "no module" : module->error.c_str();
}

}  // extern "C"
