#include "rl/replay/dual_replay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <utility>

#include "core/error.hpp"

namespace coadm::rl {

namespace {

ReplayConfig small(int safe = 100, int danger = 100) {
  ReplayConfig c;
  c.safe_capacity = safe;
  c.danger_capacity = danger;
  c.refresh_every = 1;  // exact recency in tests
  return c;
}

std::vector<float> key_of(float a, float b) { return {a, b, 0.0f}; }

// Eq. 10 and Eq. 3 for the only item of a pool: newest (t = 1), unused, TD
// error 1 (the initial largest |delta|).
double first_item_priority(const ReplayConfig& c, PoolId id) {
  const double w = id == PoolId::kSafe ? c.eps0 + c.eps1 + c.eps2 : c.eps3 + c.eps4;
  return w * std::pow(1.0 + c.td_eps, c.alpha);
}

ReplayConfig odd_config() {
  ReplayConfig c = small(4, 4);
  c.eps0 = 2.0;
  c.eps1 = 3.0;
  c.eps2 = 0.25;
  c.eps3 = 5.0;
  c.eps4 = 7.0;
  c.alpha = 0.5;
  c.td_eps = 0.5;
  return c;
}

// The safe and danger priority of one new item in each pool of r.
// r must be empty.
std::pair<double, double> first_priorities(DualReplay& r) {
  EXPECT_EQ(r.size(), 0u);
  EXPECT_EQ(r.insert(std::vector<float>{1.0f}, key_of(1, 0), false), PoolId::kSafe);
  EXPECT_EQ(r.insert(std::vector<float>{2.0f}, key_of(0, 1), true), PoolId::kDanger);
  return {r.pool(PoolId::kSafe).priority(0), r.pool(PoolId::kDanger).priority(0)};
}

}  // namespace

TEST(SumTree, SamplingFrequenciesMatchPriorities) {
  SumTree t(5);
  const double p[5] = {1, 2, 3, 0, 4};
  for (size_t i = 0; i < 5; ++i) t.set(i, p[i]);
  EXPECT_DOUBLE_EQ(t.total(), 10.0);
  Rng rng(3);
  std::vector<int> count(5, 0);
  const int n = 100000;
  for (int k = 0; k < n; ++k) count[t.find(rng.uniform() * t.total())]++;
  for (size_t i = 0; i < 5; ++i) {
    const double expected = n * p[i] / 10.0;
    // 5 standard deviations of a binomial count.
    EXPECT_NEAR(count[i], expected, 5 * std::sqrt(expected * (1 - p[i] / 10.0)) + 1) << i;
  }
  EXPECT_EQ(count[3], 0);
  t.set(3, 6);
  EXPECT_DOUBLE_EQ(t.total(), 16.0);
  EXPECT_EQ(t.find(6.5), 3u);  // [6, 12) is leaf 3
}

TEST(DualReplay, RoutesByEventAndByEq9Similarity) {
  DualReplay r(small(), 2, 3, 1);
  const std::vector<float> payload = {1, 2};
  EXPECT_EQ(r.insert(payload, key_of(1, 0), false), PoolId::kSafe);   // no danger keys yet
  EXPECT_EQ(r.insert(payload, key_of(1, 0), true), PoolId::kDanger);  // crash / near miss
  // Similar to the stored danger key (cosine 0.995 >= 0.95): danger.
  EXPECT_NEAR(r.danger_similarity(key_of(1, 0.1f)), 1.0 / std::sqrt(1.01), 1e-6);
  EXPECT_EQ(r.insert(payload, key_of(1, 0.1f), false), PoolId::kDanger);
  // Orthogonal: safe.
  EXPECT_EQ(r.insert(payload, key_of(0, 1), false), PoolId::kSafe);
  EXPECT_EQ(r.pool(PoolId::kSafe).size(), 2u);
  EXPECT_EQ(r.pool(PoolId::kDanger).size(), 2u);
}

TEST(DualReplay, EvictsTheOldestAtCapacity) {
  DualReplay r(small(4, 4), 1, 3, 1);
  for (int k = 0; k < 10; ++k) r.insert(std::vector<float>{static_cast<float>(k)}, key_of(0, 1), false);
  const PriorityPool& p = r.pool(PoolId::kSafe);
  EXPECT_EQ(p.size(), 4u);
  std::vector<float> kept;
  for (size_t s = 0; s < 4; ++s) kept.push_back(p.payload(s)[0]);
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(kept, (std::vector<float>{6, 7, 8, 9}));
}

TEST(DualReplay, UseCountAndRecencyChangePrioritiesAsEq10Says) {
  ReplayConfig c = small(10, 10);
  DualReplay r(c, 1, 3, 1);
  for (int k = 0; k < 4; ++k) r.insert(std::vector<float>{static_cast<float>(k)}, key_of(0, 1), false);
  const PriorityPool& p = r.pool(PoolId::kSafe);
  // Recency: stamps 1..4 -> t = 1/4 .. 4/4; unused: 1/(1+0).
  for (size_t s = 0; s < 4; ++s) {
    const double t = (s + 1) / 4.0;
    EXPECT_NEAR(p.eq10_weight(s), c.eps0 * t + c.eps1 * 1.0 + c.eps2, 1e-12) << s;
  }
  EXPECT_LT(p.priority(0), p.priority(3));  // newer is preferred
  // Using an item lowers its weight by eps1 (1 - 1/2).
  const double before = p.eq10_weight(2);
  const_cast<PriorityPool&>(p).mark_used(2);  // what sample() does to each drawn item
  EXPECT_NEAR(p.eq10_weight(2), before - c.eps1 * 0.5, 1e-12);
  // The danger weight has no base term: eps3 t + eps4 / (1 + num).
  r.insert(std::vector<float>{9}, key_of(1, 0), true);
  const PriorityPool& d = r.pool(PoolId::kDanger);
  EXPECT_NEAR(d.eq10_weight(0), c.eps3 * 1.0 + c.eps4 * 1.0, 1e-12);
  // TD priority (Eq. 3): p = w (|delta| + eps)^alpha.
  r.update_td(SampledBatch{{PoolId::kSafe}, {1}, {1}}, std::vector<float>{-2.0f});
  EXPECT_NEAR(p.priority(1), p.eq10_weight(1) * std::pow(2.0 + c.td_eps, c.alpha), 1e-12);
}

TEST(DualReplay, BatchesHaveTheConfiguredDangerShareAndWeights) {
  ReplayConfig c = small(500, 500);
  c.danger_share = 0.25;
  DualReplay r(c, 1, 3, 7);
  for (int k = 0; k < 300; ++k) {
    r.insert(std::vector<float>{static_cast<float>(k)}, key_of(0, 1), false);
    r.insert(std::vector<float>{static_cast<float>(k)}, key_of(1, 0), true);
  }
  const SampledBatch b = r.sample(64);
  ASSERT_EQ(b.slot.size(), 64u);
  EXPECT_EQ(std::count(b.pool.begin(), b.pool.end(), PoolId::kDanger), 16);
  EXPECT_NEAR(*std::max_element(b.weight.begin(), b.weight.end()), 1.0f, 1e-6);
  for (float w : b.weight) EXPECT_GT(w, 0.0f);
}

TEST(DualReplay, SamplingFrequenciesFollowTdPriorities) {
  ReplayConfig c = small(4, 4);
  c.eps0 = 0;  // isolate the TD term: weight = eps1/(1+num) + eps2, use counts equalized below
  c.eps1 = 0;
  c.eps2 = 1;
  c.alpha = 1;
  c.td_eps = 0;
  DualReplay r(c, 1, 3, 11);
  for (int k = 0; k < 4; ++k) r.insert(std::vector<float>{static_cast<float>(k)}, key_of(0, 1), false);
  SampledBatch all{{PoolId::kSafe, PoolId::kSafe, PoolId::kSafe, PoolId::kSafe}, {0, 1, 2, 3}, {1, 1, 1, 1}};
  r.update_td(all, std::vector<float>{1, 2, 3, 4});
  std::map<size_t, int> count;
  const int batches = 5000;
  for (int k = 0; k < batches; ++k) {
    for (size_t s : r.sample(4).slot) count[s]++;
  }
  const double n = 4.0 * batches;
  for (size_t s = 0; s < 4; ++s) {
    const double p = (s + 1) / 10.0;
    EXPECT_NEAR(count[s] / n, p, 0.01) << s;  // stratified sampling is tighter than binomial
  }
}

TEST(DualReplay, SinglePoolIsAConfigurationOfTheSameCode) {
  ReplayConfig c = small(50, 50);
  c.dual = false;
  DualReplay r(c, 1, 3, 1);
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(r.insert(std::vector<float>{1}, key_of(1, 0), k % 2 == 0), PoolId::kSafe);
  }
  EXPECT_EQ(r.pool(PoolId::kDanger).size(), 0u);
  const SampledBatch b = r.sample(10);
  EXPECT_EQ(std::count(b.pool.begin(), b.pool.end(), PoolId::kSafe), 10);
}

TEST(DualReplay, SaveAndLoadKeepItemsPrioritiesAndRouting) {
  ReplayConfig c = small(8, 8);
  DualReplay r(c, 2, 3, 5);
  for (int k = 0; k < 13; ++k) {
    r.insert(std::vector<float>{static_cast<float>(k), -1.0f}, key_of(k % 3, 1), k % 4 == 0);
  }
  const SampledBatch b = r.sample(4);
  r.update_td(b, std::vector<float>{0.5f, 2.0f, 1.0f, 3.0f});
  const std::string bytes = r.save();
  // save() reserves its exact size (no reallocation of gigabytes): the pools
  // say what they append.
  for (PoolId id : {PoolId::kSafe, PoolId::kDanger}) {
    std::string one;
    r.pool(id).save(one);
    EXPECT_EQ(one.size(), r.pool(id).saved_bytes());
  }
  // The reserve is exact: magic, the two pools, the danger keys' ring.
  EXPECT_EQ(bytes.size(), 5 * sizeof(uint64_t) + r.pool(PoolId::kSafe).saved_bytes() +
                              r.pool(PoolId::kDanger).saved_bytes() + c.danger_keys * 3 * sizeof(float));
  DualReplay back(c, 2, 3, 99);
  back.load(bytes, "ckpt");
  for (PoolId id : {PoolId::kSafe, PoolId::kDanger}) {
    ASSERT_EQ(back.pool(id).size(), r.pool(id).size());
    for (size_t s = 0; s < r.pool(id).size(); ++s) {
      EXPECT_EQ(back.pool(id).payload(s)[0], r.pool(id).payload(s)[0]);
      EXPECT_DOUBLE_EQ(back.pool(id).priority(s), r.pool(id).priority(s));
      EXPECT_EQ(back.pool(id).uses(s), r.pool(id).uses(s));
    }
  }
  EXPECT_DOUBLE_EQ(back.danger_similarity(key_of(1, 1)), r.danger_similarity(key_of(1, 1)));
  // Later inserts behave the same (FIFO position, clock).
  EXPECT_EQ(back.insert(std::vector<float>{7, 7}, key_of(0, 1), false),
            r.insert(std::vector<float>{7, 7}, key_of(0, 1), false));
  DualReplay other(small(16, 8), 2, 3, 1);
  EXPECT_THROW(other.load(bytes, "ckpt"), UserError);
  EXPECT_THROW(back.load(bytes.substr(0, bytes.size() / 2), "ckpt"), UserError);
}

TEST(DualReplay, BuiltFromATemporaryConfigKeepsIt) {
  // The config argument is gone when the constructor returns.
  DualReplay r(odd_config(), 1, 3, 1);
  EXPECT_EQ(r.config().eps2, 0.25);
  const auto [safe, danger] = first_priorities(r);
  EXPECT_DOUBLE_EQ(safe, first_item_priority(odd_config(), PoolId::kSafe));
  EXPECT_DOUBLE_EQ(danger, first_item_priority(odd_config(), PoolId::kDanger));
  EXPECT_EQ(r.pool(PoolId::kSafe).capacity(), 4u);
  const SampledBatch b = r.sample(4);
  EXPECT_EQ(b.slot.size(), 4u);

  // A pool alone, from a temporary and from a config that changes and goes away.
  PriorityPool temp(4, 1, 3, PoolId::kSafe, odd_config());
  temp.insert(std::vector<float>{1.0f}, key_of(1, 0));
  EXPECT_DOUBLE_EQ(temp.priority(0), first_item_priority(odd_config(), PoolId::kSafe));
  auto cfg = std::make_unique<ReplayConfig>(odd_config());
  PriorityPool pool(4, 1, 3, PoolId::kDanger, *cfg);
  cfg->eps3 = 100.0;
  cfg->alpha = 3.0;
  pool.insert(std::vector<float>{1.0f}, key_of(1, 0));
  EXPECT_DOUBLE_EQ(pool.priority(0), first_item_priority(odd_config(), PoolId::kDanger));
  cfg.reset();
  pool.refresh();
  EXPECT_DOUBLE_EQ(pool.priority(0), first_item_priority(odd_config(), PoolId::kDanger));
}

TEST(DualReplay, CopiesAndMovesOutliveTheirSource) {
  const ReplayConfig a = odd_config();
  ReplayConfig other = small(4, 4);
  other.eps2 = 40.0;
  other.eps4 = 60.0;
  std::optional<DualReplay> src;
  src.emplace(a, 1, 3, 1);
  DualReplay copied(*src);
  DualReplay copy_assigned(other, 1, 3, 2);
  copy_assigned = *src;
  DualReplay moved(std::move(*src));
  src.reset();
  src.emplace(a, 1, 3, 1);
  DualReplay move_assigned(other, 1, 3, 2);
  move_assigned = std::move(*src);
  // The sources are gone and a replay of another config lives where they were.
  src.reset();
  src.emplace(other, 1, 3, 3);
  const double safe = first_item_priority(a, PoolId::kSafe), danger = first_item_priority(a, PoolId::kDanger);
  for (DualReplay* r : {&copied, &copy_assigned, &moved, &move_assigned}) {
    EXPECT_EQ(r->config().eps2, a.eps2);
    const auto [s, d] = first_priorities(*r);
    EXPECT_DOUBLE_EQ(s, safe);
    EXPECT_DOUBLE_EQ(d, danger);
    EXPECT_EQ(r->sample(2).slot.size(), 2u);
  }
  const auto [s, d] = first_priorities(*src);
  EXPECT_DOUBLE_EQ(s, first_item_priority(other, PoolId::kSafe));
  EXPECT_DOUBLE_EQ(d, first_item_priority(other, PoolId::kDanger));
}

}  // namespace coadm::rl
