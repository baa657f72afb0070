/*
 * coadm/onboard.h: the COADM onboard decision module (DESIGN.md section 6,
 * "End"), a small shared library (libcoadm_onboard.so) with a plain C
 * interface. It loads an exported actor file (actor.pt, the format of
 * src/rl/actor_model.hpp) and decides one UAV's action from that UAV's own
 * local observation and recurrent state: decentralized execution, no
 * libtorch, no other UAV's data.
 *
 * Intended use: one module instance (handle) per UAV.
 *
 *   char err[256];
 *   coadm_onboard* m = NULL;
 *   if (coadm_onboard_open("actor.pt", &m, err, sizeof err) != COADM_ONBOARD_OK) {
 *     fprintf(stderr, "%s\n", err);  ...
 *   }
 *   coadm_onboard_info info;
 *   coadm_onboard_get_info(m, &info);
 *   float* state = malloc(info.state_size * sizeof(float));
 *   coadm_onboard_reset(m, state, info.state_size);           // episode start
 *   every decision period (sim: 0.1 s):
 *     coadm_onboard_decide(m, my_id, obs, info.obs_dim, state, info.state_size,
 *                          action, COADM_ONBOARD_ACTION_DIM);
 *   coadm_onboard_close(m);
 *
 * Observation: the info.obs_dim floats of the simulator's local observation
 * (src/sim/observation.hpp, `coadm describe-obs` prints the layout), raw
 * (the module applies the normalizer the actor was trained with). The actor
 * was trained for one airframe (info.airframe) and one observation layout;
 * the caller checks both before flying.
 *
 * Action: COADM_ONBOARD_ACTION_DIM (4) floats in [-1, 1], deterministic:
 * tanh(mean) of a Gaussian actor, or the greedy row of the discrete action
 * table for a Q-head actor (QMIX, MA2D3QN). Mapping to commands:
 * src/sim/actions.hpp (multi-rotor: velocity forward, left, up in the heading
 * frame, yaw rate; fixed-wing: airspeed, bank, flight-path angle, unused).
 *
 * Recurrent state: info.state_size floats owned by the caller, updated in
 * place by every decision, zeroed by coadm_onboard_reset. For an ordinary
 * actor it is the GRU's hidden state (info.hidden floats).
 *
 * Actors that read the prediction network's embedding (trained with the
 * predictor feeding the actor; info.embedding_dim > 0) also need the UAV's
 * environment-information graph at each decision: call
 * coadm_onboard_decide_graph with this decision's graph frame (see there);
 * coadm_onboard_decide refuses them with COADM_ONBOARD_E_GRAPH. Their
 * recurrent state also holds the window of the last info.graph_window frames.
 *
 * Errors: every function returns an integer status (COADM_ONBOARD_OK = 0 or
 * a COADM_ONBOARD_E_* code) and never aborts or throws on bad input (missing
 * or damaged files, null pointers, wrong lengths, out-of-range agent ids,
 * non-finite inputs). On an error nothing the caller passed in is changed.
 * The message of the last failed call on a handle is
 * coadm_onboard_last_error(handle); coadm_onboard_open writes its message
 * into the caller's buffer (it has no handle yet).
 *
 * Threads: handles are independent (no shared mutable state); distinct
 * handles may be used from distinct threads at the same time. One handle is
 * not safe to use from two threads at once (it keeps scratch buffers and the
 * last error). Decisions allocate no memory: coadm_onboard_open sizes every
 * buffer (it runs one decision on zeros).
 *
 * Link: -lcoadm_onboard (C or C++; the library needs libstdc++ at run time).
 */
#ifndef COADM_ONBOARD_H
#define COADM_ONBOARD_H

#include <stddef.h>
#include <stdint.h>

#if defined(COADM_ONBOARD_BUILD)
#define COADM_ONBOARD_API __attribute__((visibility("default")))
#else
#define COADM_ONBOARD_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Version of this interface (the functions and coadm_onboard_info). */
#define COADM_ONBOARD_ABI_VERSION 1
/* Floats of one action. */
#define COADM_ONBOARD_ACTION_DIM 4

/* Status codes. */
#define COADM_ONBOARD_OK 0
/* A null pointer, a buffer of the wrong length, an agent id out of range or
   a non-finite observation or graph value. */
#define COADM_ONBOARD_E_ARGUMENT 1
/* The actor file is missing, unreadable, truncated, corrupted, not an actor
   file, or holds an actor of an impossible shape. */
#define COADM_ONBOARD_E_FILE 2
/* The wrong entry point for this actor: coadm_onboard_decide on an actor that
   needs graph frames, or coadm_onboard_decide_graph on one that does not. */
#define COADM_ONBOARD_E_GRAPH 3
/* Out of memory or an internal error (a bug; the message says what). */
#define COADM_ONBOARD_E_INTERNAL 4

/* One module instance: a loaded actor and its scratch buffers (opaque). */
typedef struct coadm_onboard coadm_onboard;

/* What a loaded actor expects and gives. */
typedef struct coadm_onboard_info {
  int obs_dim;       /* floats of the local observation a decision reads */
  int action_dim;    /* floats of an action: COADM_ONBOARD_ACTION_DIM */
  int state_size;    /* floats of recurrent state per UAV (caller-owned) */
  int n_agents;      /* agent ids 0 .. n_agents - 1 (the swarm size trained for) */
  int hidden;        /* GRU width: the first `hidden` floats of the state */
  int q_actions;     /* 0: Gaussian head; > 0: Q head over that many discrete actions */
  char airframe[16]; /* "multirotor" or "fixedwing", NUL-terminated */
  char algo[32];     /* algorithm that trained it ("coadm", "qmix", ...), NUL-terminated,
                        cut to 31 characters */
  uint64_t version;  /* policy version (learner updates at export) */
  /* Graph input (coadm_onboard_decide_graph); all 0 when the actor reads no
     embedding. Frame sizes: x graph_nodes * graph_features floats, adj
     graph_nodes * graph_nodes, mask graph_nodes. */
  int embedding_dim;   /* floats of the self node's embedding the actor reads */
  int graph_uavs;      /* UAV nodes (slot = UAV id) */
  int graph_obstacles; /* obstacle nodes (nearest sensed obstacles) */
  int graph_nodes;     /* graph_uavs + graph_obstacles */
  int graph_features;  /* floats per node (15) */
  int graph_window;    /* frames the predictor reads (the newest last) */
  /* The normalization the frames are built with (src/rl/predict/graph.hpp,
     GraphScale). */
  double graph_position_m, graph_speed_mps, graph_accel_mps2, graph_rate_rps;
  double graph_edge_range_m, graph_decision_dt_s;
} coadm_onboard_info;

/* One decision's environment-information graph of one UAV, built from that
   UAV's own view exactly as src/rl/predict/graph.hpp describes (GraphBuilder):
   node features in the formation frame (x), the normalized adjacency
   D^-1/2 (A + I) D^-1/2 over the present nodes (adj, row-major) and the
   presence mask (mask, 1 present, 0 absent). */
typedef struct coadm_onboard_graph_frame {
  const float* x; /* graph_nodes x graph_features */
  size_t x_len;
  const float* adj; /* graph_nodes x graph_nodes */
  size_t adj_len;
  const float* mask; /* graph_nodes */
  size_t mask_len;
} coadm_onboard_graph_frame;

/* COADM_ONBOARD_ABI_VERSION of the library actually loaded. */
COADM_ONBOARD_API int coadm_onboard_abi_version(void);

/* Name of a status code ("ok", "argument", "file", "graph", "internal",
   "unknown"); a static string. */
COADM_ONBOARD_API const char* coadm_onboard_status_name(int status);

/* Loads the actor file at `path` into a new handle (*out; NULL on failure).
   On failure the message (naming the file and the reason) is written to
   `error` (error_size bytes, always NUL-terminated, cut when too long;
   error may be NULL when error_size is 0). Returns COADM_ONBOARD_E_FILE for
   file problems, COADM_ONBOARD_E_ARGUMENT for a NULL path or out. */
COADM_ONBOARD_API int coadm_onboard_open(const char* path, coadm_onboard** out, char* error,
                                         size_t error_size);

/* Frees a handle (NULL is ignored). */
COADM_ONBOARD_API void coadm_onboard_close(coadm_onboard* module);

/* Fills *info. */
COADM_ONBOARD_API int coadm_onboard_get_info(const coadm_onboard* module, coadm_onboard_info* info);

/* Start of an episode: zeroes the UAV's recurrent state (state_len must be
   info.state_size). */
COADM_ONBOARD_API int coadm_onboard_reset(coadm_onboard* module, float* state, size_t state_len);

/* One decision of UAV `agent` (0 .. n_agents - 1, the UAV's index in the
   swarm): obs (obs_len = info.obs_dim floats, finite), its recurrent state
   (state_len = info.state_size, updated in place) -> action (action_len =
   COADM_ONBOARD_ACTION_DIM floats in [-1, 1]). Refuses actors with
   embedding_dim > 0 (COADM_ONBOARD_E_GRAPH). */
COADM_ONBOARD_API int coadm_onboard_decide(coadm_onboard* module, int agent, const float* obs,
                                           size_t obs_len, float* state, size_t state_len,
                                           float* action, size_t action_len);

/* One decision of an actor that reads the prediction network's embedding:
   as coadm_onboard_decide plus this decision's graph frame (sizes from
   info). The frame joins the window of the last graph_window frames kept in
   the state (fewer after a reset: the older slots stay empty), the
   predictor runs over the window and the self node's embedding (node
   `agent`) completes the actor's input. Refuses actors without one
   (COADM_ONBOARD_E_GRAPH). */
COADM_ONBOARD_API int coadm_onboard_decide_graph(coadm_onboard* module, int agent, const float* obs,
                                                 size_t obs_len,
                                                 const coadm_onboard_graph_frame* frame,
                                                 float* state, size_t state_len, float* action,
                                                 size_t action_len);

/* Message of the last failed call on this handle ("" when none; "no module"
   for NULL). Valid until the next call on the handle. */
COADM_ONBOARD_API const char* coadm_onboard_last_error(const coadm_onboard* module);

#ifdef __cplusplus
}
#endif

#endif /* COADM_ONBOARD_H */
