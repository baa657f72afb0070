// Dual prioritized experience pool (paper Section 3.6): a safe pool and a
// danger pool, each a prioritized FIFO buffer over a sum tree.
//
// Routing (Eq. 9): an item goes to the danger pool when it carries a crash or
// near miss (danger_event, decided by the caller from distances under c0), or
// when its key is similar to the stored danger keys:
//   flag = sum_k dan_k exp_k / (sqrt(sum_k dan_k^2) sqrt(sum_k exp_k^2))
// (cosine similarity of the new key `exp` and a danger key `dan`), compared
// with the `danger_keys` most recent danger keys; flag >= threshold -> danger.
// Otherwise it goes to the safe pool. With dual = false there is one pool (the
// ablation): every item is safe and batches have no danger share.
//
// Priority of item i (Eq. 10 with the Eq. 3 TD priority):
//   safe:   w_i = eps0 t_i + eps1 / (1 + num_i) + eps2
//   danger: w_i = eps3 t_i + eps4 / (1 + num_i)
//   p_i = w_i (|delta_i| + td_eps)^alpha,  delta_i = Q - Q_target (Eq. 3)
// t_i in (0, 1] is the recency of the item among its pool's contents
// ((stamp - oldest + 1) / (newest - oldest + 1)), num_i its use count (the
// paper's 1/num_i, shifted so unused items are defined). New items take the
// largest |delta| seen so far. Recency of all items is refreshed every
// `refresh_every` insertions (O(n) rebuild) and a sampled item's whenever its
// use count or TD error changes.
//
// Batches: round(danger_share * batch) items from the danger pool (fewer if it
// is empty), the rest from the safe pool, each stratified by priority; the two
// pools are sampled in parallel. Importance-sampling weights
// (N P(i))^-beta / max, P(i) = share_pool p_i / sum_pool p.
// Items are fixed-size float payloads (e.g. a sequence of decisions with
// burn-in for the GRU) plus a key vector used for routing.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "rl/replay/sum_tree.hpp"

namespace coadm::rl {

struct ReplayConfig {
  bool dual = true;
  int safe_capacity = 50000;    // Table 4 safety_buffer
  int danger_capacity = 50000;  // Table 4 danger_buffer
  double danger_share = 0.3;    // share of each batch from the danger pool
  double similarity_threshold = 0.95;  // Eq. 9
  int danger_keys = 256;        // recent danger keys compared against (bounds the cost)
  double eps0 = 1.0, eps1 = 0.5, eps2 = 0.1;  // Eq. 10, safe samples
  double eps3 = 1.0, eps4 = 0.5;              // Eq. 10, danger samples
  double td_eps = 1e-3;         // Eq. 3 epsilon
  double alpha = 0.6;           // priority exponent
  double beta = 0.4;            // importance-sampling exponent
  int refresh_every = 1000;     // insertions between recency refreshes
};

enum class PoolId : uint8_t { kSafe = 0, kDanger = 1 };

// One prioritized FIFO pool. It keeps its own copy of the configuration: a
// pool built from a temporary config, or copied or moved (with its
// DualReplay), never refers to another object's.
class PriorityPool {
 public:
  PriorityPool(size_t capacity, size_t payload_dim, size_t key_dim, PoolId id,
               const ReplayConfig& cfg);
  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  PoolId id() const { return id_; }
  // Inserts (evicting the oldest item when full); returns the slot.
  size_t insert(std::span<const float> payload, std::span<const float> key);
  // n slots stratified by priority, with their probability p_i / total.
  void sample(size_t n, Rng& rng, std::vector<size_t>& slots, std::vector<double>& probs);
  void set_td(size_t slot, double td);
  void mark_used(size_t slot);
  double eq10_weight(size_t slot) const;
  double priority(size_t slot) const { return tree_.get(slot); }
  double total_priority() const { return tree_.total(); }
  uint32_t uses(size_t slot) const { return uses_[slot]; }
  uint64_t stamp(size_t slot) const { return stamp_[slot]; }
  std::span<const float> payload(size_t slot) const;
  std::span<const float> key(size_t slot) const;
  // Recomputes every priority (recency moves as items arrive).
  void refresh();
  // Contents and counters as bytes (appended to out); load checks the sizes.
  void save(std::string& out) const;
  size_t saved_bytes() const;  // what save() appends
  void load(const std::string& in, size_t& pos, const std::string& origin);

 private:
  double compute_priority(size_t slot) const;
  double recency(size_t slot) const;

  size_t capacity_, payload_dim_, key_dim_;
  PoolId id_;
  ReplayConfig cfg_;  // by value (see above)
  SumTree tree_;
  std::vector<float> payload_, key_;
  std::vector<uint64_t> stamp_;
  std::vector<uint32_t> uses_;
  std::vector<double> td_;
  size_t size_ = 0, next_ = 0;
  uint64_t clock_ = 0, since_refresh_ = 0;
  double max_td_ = 1.0;
};

struct SampledBatch {
  std::vector<PoolId> pool;    // (batch)
  std::vector<size_t> slot;    // (batch)
  std::vector<float> weight;   // (batch) importance-sampling weights, max 1
};

class DualReplay {
 public:
  DualReplay(const ReplayConfig& cfg, size_t payload_dim, size_t key_dim, uint64_t seed);

  // Routes and stores one item; danger_event: crash or near miss in it.
  PoolId insert(std::span<const float> payload, std::span<const float> key, bool danger_event);
  SampledBatch sample(size_t batch);
  // TD errors of a sampled batch (Eq. 3), one per item.
  void update_td(const SampledBatch& b, std::span<const float> td);

  const PriorityPool& pool(PoolId id) const { return id == PoolId::kSafe ? safe_ : danger_; }
  std::span<const float> payload(PoolId id, size_t slot) const { return pool(id).payload(slot); }
  size_t size() const { return safe_.size() + danger_.size(); }
  const ReplayConfig& config() const { return cfg_; }  // held by value, like the pools'
  // Eq. 9: the largest cosine similarity of key to the recent danger keys.
  double danger_similarity(std::span<const float> key) const;
  // Both pools and the recent danger keys (checkpoints with save_replay).
  // The sampling RNG streams restart from the seed. load throws UserError
  // naming origin when the sizes differ from this pool's.
  std::string save() const;
  void load(const std::string& bytes, const std::string& origin);

 private:
  ReplayConfig cfg_;
  size_t key_dim_;
  PriorityPool safe_, danger_;
  Rng rng_safe_, rng_danger_;
  std::vector<float> recent_keys_;  // ring of danger keys (danger_keys x key_dim)
  size_t recent_count_ = 0, recent_next_ = 0;
};

}  // namespace coadm::rl
