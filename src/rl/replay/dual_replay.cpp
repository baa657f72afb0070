#include "rl/replay/dual_replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>

#include "core/error.hpp"

namespace coadm::rl {

PriorityPool::PriorityPool(size_t capacity, size_t payload_dim, size_t key_dim, PoolId id,
                           const ReplayConfig& cfg)
    : capacity_(capacity),
      payload_dim_(payload_dim),
      key_dim_(key_dim),
      id_(id),
      cfg_(cfg),
      tree_(capacity),
      payload_(capacity * payload_dim),
      key_(capacity * key_dim),
      stamp_(capacity, 0),
      uses_(capacity, 0),
      td_(capacity, 0.0) {}

std::span<const float> PriorityPool::payload(size_t slot) const {
  return {payload_.data() + slot * payload_dim_, payload_dim_};
}
std::span<const float> PriorityPool::key(size_t slot) const {
  return {key_.data() + slot * key_dim_, key_dim_};
}

double PriorityPool::recency(size_t slot) const {
  // Oldest stored item: the one about to be overwritten when full.
  const uint64_t newest = clock_;
  const uint64_t oldest = size_ < capacity_ ? 1 : clock_ - capacity_ + 1;
  return static_cast<double>(stamp_[slot] - oldest + 1) / static_cast<double>(newest - oldest + 1);
}

double PriorityPool::eq10_weight(size_t slot) const {
  const double t = recency(slot), use = 1.0 / (1.0 + uses_[slot]);
  return id_ == PoolId::kSafe ? cfg_.eps0 * t + cfg_.eps1 * use + cfg_.eps2
                              : cfg_.eps3 * t + cfg_.eps4 * use;
}

double PriorityPool::compute_priority(size_t slot) const {
  return eq10_weight(slot) * std::pow(std::abs(td_[slot]) + cfg_.td_eps, cfg_.alpha);
}

size_t PriorityPool::insert(std::span<const float> payload, std::span<const float> key) {
  COADM_CHECK(payload.size() == payload_dim_ && key.size() == key_dim_, "replay item has the wrong size");
  COADM_CHECK(capacity_ > 0, "insert into a pool of capacity 0");
  const size_t slot = next_;
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
  std::copy(payload.begin(), payload.end(), payload_.begin() + static_cast<std::ptrdiff_t>(slot * payload_dim_));
  std::copy(key.begin(), key.end(), key_.begin() + static_cast<std::ptrdiff_t>(slot * key_dim_));
  stamp_[slot] = ++clock_;
  uses_[slot] = 0;
  td_[slot] = max_td_;  // new items are sampled at least once soon
  if (++since_refresh_ >= static_cast<uint64_t>(std::max(1, cfg_.refresh_every))) {
    refresh();
  } else {
    tree_.set(slot, compute_priority(slot));
  }
  return slot;
}

void PriorityPool::refresh() {
  since_refresh_ = 0;
  for (size_t s = 0; s < size_; ++s) tree_.set_lazy(s, compute_priority(s));
  tree_.rebuild();
}

namespace {

template <typename T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void put_array(std::string& out, const T* data, size_t n) {
  out.append(reinterpret_cast<const char*>(data), n * sizeof(T));
}
template <typename T>
void get(const std::string& in, size_t& pos, T* data, size_t n, const std::string& origin) {
  if (in.size() - pos < n * sizeof(T) || pos > in.size()) {
    throw UserError(origin + ": experience pool data is truncated");
  }
  std::memcpy(data, in.data() + pos, n * sizeof(T));
  pos += n * sizeof(T);
}

}  // namespace

void PriorityPool::save(std::string& out) const {
  put<uint64_t>(out, capacity_);
  put<uint64_t>(out, payload_dim_);
  put<uint64_t>(out, key_dim_);
  put<uint64_t>(out, size_);
  put<uint64_t>(out, next_);
  put<uint64_t>(out, clock_);
  put<uint64_t>(out, since_refresh_);
  put<double>(out, max_td_);
  put_array(out, payload_.data(), size_ * payload_dim_);
  put_array(out, key_.data(), size_ * key_dim_);
  put_array(out, stamp_.data(), size_);
  put_array(out, uses_.data(), size_);
  put_array(out, td_.data(), size_);
}

size_t PriorityPool::saved_bytes() const {
  return 7 * sizeof(uint64_t) + sizeof(double) + size_ * payload_dim_ * sizeof(float) +
         size_ * key_dim_ * sizeof(float) + size_ * (sizeof(uint64_t) + sizeof(uint32_t) + sizeof(double));
}

void PriorityPool::load(const std::string& in, size_t& pos, const std::string& origin) {
  uint64_t h[7];
  get(in, pos, h, 7, origin);
  if (h[0] != capacity_ || h[1] != payload_dim_ || h[2] != key_dim_ || h[3] > capacity_ || (capacity_ > 0 && h[4] >= capacity_)) {
    throw UserError(origin + ": experience pool of capacity " + std::to_string(h[0]) + " x item " +
                    std::to_string(h[1]) + " floats does not fit this run's " + std::to_string(capacity_) +
                    " x " + std::to_string(payload_dim_));
  }
  size_ = h[3];
  next_ = h[4];
  clock_ = h[5];
  since_refresh_ = h[6];
  get(in, pos, &max_td_, 1, origin);
  get(in, pos, payload_.data(), size_ * payload_dim_, origin);
  get(in, pos, key_.data(), size_ * key_dim_, origin);
  get(in, pos, stamp_.data(), size_, origin);
  get(in, pos, uses_.data(), size_, origin);
  get(in, pos, td_.data(), size_, origin);
  if (capacity_ == 0) return;
  for (size_t s = size_; s < capacity_; ++s) tree_.set_lazy(s, 0.0);
  refresh();
}

void PriorityPool::set_td(size_t slot, double td) {
  td_[slot] = std::abs(td);
  max_td_ = std::max(max_td_, td_[slot]);
  tree_.set(slot, compute_priority(slot));
}

void PriorityPool::mark_used(size_t slot) {
  ++uses_[slot];
  tree_.set(slot, compute_priority(slot));
}

void PriorityPool::sample(size_t n, Rng& rng, std::vector<size_t>& slots, std::vector<double>& probs) {
  slots.clear();
  probs.clear();
  if (n == 0 || size_ == 0) return;
  const double total = tree_.total();
  const double seg = total / static_cast<double>(n);
  for (size_t k = 0; k < n; ++k) {
    const double u = std::min(seg * (static_cast<double>(k) + rng.uniform()), std::nextafter(total, 0.0));
    const size_t s = tree_.find(u);
    slots.push_back(s);
    probs.push_back(tree_.get(s) / total);
  }
}

DualReplay::DualReplay(const ReplayConfig& cfg, size_t payload_dim, size_t key_dim, uint64_t seed)
    : cfg_(cfg),
      key_dim_(key_dim),
      safe_(static_cast<size_t>(cfg.safe_capacity), payload_dim, key_dim, PoolId::kSafe, cfg_),
      danger_(cfg.dual ? static_cast<size_t>(cfg.danger_capacity) : 0, payload_dim, key_dim,
              PoolId::kDanger, cfg_),
      rng_safe_(seed),
      rng_danger_(seed ^ 0xda9e7ULL),
      recent_keys_(static_cast<size_t>(std::max(0, cfg.danger_keys)) * key_dim) {
  if (cfg.safe_capacity < 1) throw UserError("replay: safe_capacity must be at least 1");
  if (cfg.dual && cfg.danger_capacity < 1) throw UserError("replay: danger_capacity must be at least 1");
}

double DualReplay::danger_similarity(std::span<const float> key) const {
  double kn = 0;
  for (float x : key) kn += static_cast<double>(x) * x;
  if (kn <= 0) return 0.0;
  double best = -1.0;
  for (size_t r = 0; r < recent_count_; ++r) {
    const float* d = recent_keys_.data() + r * key_dim_;
    double dot = 0, dn = 0;
    for (size_t k = 0; k < key_dim_; ++k) {
      dot += static_cast<double>(d[k]) * key[k];
      dn += static_cast<double>(d[k]) * d[k];
    }
    if (dn > 0) best = std::max(best, dot / std::sqrt(dn * kn));  // Eq. 9
  }
  return best;
}

PoolId DualReplay::insert(std::span<const float> payload, std::span<const float> key, bool danger_event) {
  const bool danger =
      cfg_.dual && (danger_event || danger_similarity(key) >= cfg_.similarity_threshold);
  if (!danger) {
    safe_.insert(payload, key);
    return PoolId::kSafe;
  }
  danger_.insert(payload, key);
  if (!recent_keys_.empty()) {
    std::copy(key.begin(), key.end(), recent_keys_.begin() + static_cast<std::ptrdiff_t>(recent_next_ * key_dim_));
    recent_next_ = (recent_next_ + 1) % static_cast<size_t>(cfg_.danger_keys);
    recent_count_ = std::min(recent_count_ + 1, static_cast<size_t>(cfg_.danger_keys));
  }
  return PoolId::kDanger;
}

SampledBatch DualReplay::sample(size_t batch) {
  size_t n_danger = cfg_.dual && danger_.size() > 0
                        ? static_cast<size_t>(std::lround(cfg_.danger_share * static_cast<double>(batch)))
                        : 0;
  if (safe_.size() == 0) n_danger = batch;
  if (danger_.size() == 0) n_danger = 0;
  const size_t n_safe = batch - n_danger;
  std::vector<size_t> ss, ds;
  std::vector<double> sp, dp;
  // The two pools are sampled in parallel.
  auto danger_job = std::async(std::launch::async, [&] { danger_.sample(n_danger, rng_danger_, ds, dp); });
  safe_.sample(n_safe, rng_safe_, ss, sp);
  danger_job.get();

  SampledBatch b;
  const double n_total = static_cast<double>(size());
  const double share_d = batch ? static_cast<double>(ds.size()) / static_cast<double>(batch) : 0.0;
  const double share_s = 1.0 - share_d;
  std::vector<double> w;
  for (size_t k = 0; k < ss.size(); ++k) {
    b.pool.push_back(PoolId::kSafe);
    b.slot.push_back(ss[k]);
    w.push_back(std::pow(n_total * share_s * sp[k], -cfg_.beta));
  }
  for (size_t k = 0; k < ds.size(); ++k) {
    b.pool.push_back(PoolId::kDanger);
    b.slot.push_back(ds[k]);
    w.push_back(std::pow(n_total * share_d * dp[k], -cfg_.beta));
  }
  const double wmax = w.empty() ? 1.0 : *std::max_element(w.begin(), w.end());
  for (double x : w) b.weight.push_back(static_cast<float>(x / wmax));
  // Each sampled item has been used once more (Eq. 10 num_i).
  for (size_t k = 0; k < b.slot.size(); ++k) {
    (b.pool[k] == PoolId::kSafe ? safe_ : danger_).mark_used(b.slot[k]);
  }
  return b;
}

void DualReplay::update_td(const SampledBatch& b, std::span<const float> td) {
  COADM_CHECK(td.size() == b.slot.size(), "one TD error per sampled item");
  for (size_t k = 0; k < td.size(); ++k) {
    (b.pool[k] == PoolId::kSafe ? safe_ : danger_).set_td(b.slot[k], td[k]);
  }
}

std::string DualReplay::save() const {
  std::string out;
  // Its exact size up front: a pool of gigabytes grown by appends would
  // hold up to twice that while it reallocates.
  out.reserve(sizeof(uint64_t) * 5 + safe_.saved_bytes() + danger_.saved_bytes() +
              recent_keys_.size() * sizeof(recent_keys_[0]));
  const uint64_t magic = 0x59414c5045524443ull;  // "CDREPLAY"
  put(out, magic);
  safe_.save(out);
  danger_.save(out);
  put<uint64_t>(out, key_dim_);
  put<uint64_t>(out, recent_keys_.size());
  put<uint64_t>(out, recent_count_);
  put<uint64_t>(out, recent_next_);
  put_array(out, recent_keys_.data(), recent_keys_.size());
  return out;
}

void DualReplay::load(const std::string& bytes, const std::string& origin) {
  size_t pos = 0;
  uint64_t magic = 0;
  get(bytes, pos, &magic, 1, origin);
  if (magic != 0x59414c5045524443ull) throw UserError(origin + ": not an experience pool");
  safe_.load(bytes, pos, origin);
  danger_.load(bytes, pos, origin);
  uint64_t h[4];
  get(bytes, pos, h, 4, origin);
  if (h[0] != key_dim_ || h[1] != recent_keys_.size() || h[2] > static_cast<uint64_t>(cfg_.danger_keys) ||
      (cfg_.danger_keys > 0 && h[3] >= static_cast<uint64_t>(cfg_.danger_keys))) {
    throw UserError(origin + ": experience pool danger keys do not fit this run");
  }
  recent_count_ = h[2];
  recent_next_ = h[3];
  get(bytes, pos, recent_keys_.data(), recent_keys_.size(), origin);
  if (pos != bytes.size()) throw UserError(origin + ": trailing bytes after the experience pool");
}

}  // namespace coadm::rl
