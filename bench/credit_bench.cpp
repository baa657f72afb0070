// Hybrid credit allocation (src/rl/credit/credit.hpp): one learner batch of 256
// transitions x 7 agents, float, about 10% dead agents, team rewards on both
// sides of the local and value sums; and GLPK's simplex on the same LPs for scale.
// Run: build/bench/credit_bench.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "rl/credit/credit.hpp"
#include "rl/credit/credit_lp_glpk.hpp"

namespace {

using namespace coadm;

constexpr size_t kBatch = 256, kAgents = 7;

struct Inputs {
  std::vector<float> c, local, team, alive;
};

Inputs make_inputs() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f), unit(0.0f, 1.0f);
  Inputs x;
  x.c.resize(kBatch * kAgents);
  x.local.resize(kBatch * kAgents);
  x.alive.resize(kBatch * kAgents);
  x.team.resize(kBatch);
  for (size_t b = 0; b < kBatch; ++b) {
    float sum = 0.0f;
    for (size_t j = 0; j < kAgents; ++j) {
      const size_t i = b * kAgents + j;
      x.c[i] = u(rng), x.local[i] = u(rng), x.alive[i] = unit(rng) < 0.1f ? 0.0f : 1.0f;
      if (x.alive[i] != 0.0f) sum += x.local[i];
    }
    x.team[b] = sum + 2.0f * u(rng);
  }
  return x;
}

void BM_CreditAllocation(benchmark::State& st) {
  const Inputs x = make_inputs();
  std::vector<float> r(kBatch * kAgents);
  std::vector<int32_t> iters(kBatch);
  std::vector<double> residual(kBatch);
  rl::CreditAllocator alloc;
  const rl::CreditBatch<float> in{kAgents, x.c, x.local, x.team, x.alive};
  const rl::CreditResult<float> out{r, iters, residual};
  alloc.allocate(in, out);  // warm-up: sizes the workspace
  for (auto _ : st) {
    alloc.allocate(in, out);
    benchmark::DoNotOptimize(r.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<int64_t>(kBatch));
  st.SetLabel("transitions (256 x 7 agents per batch)");
}
BENCHMARK(BM_CreditAllocation)->Unit(benchmark::kMicrosecond);

// The reference: one GLPK simplex per transition (alive agents only), same batch.
void BM_CreditGlpkReference(benchmark::State& st) {
  const Inputs x = make_inputs();
  const double rho = rl::CreditOptions{}.rho;
  std::vector<double> c, local;
  for (auto _ : st) {
    for (size_t b = 0; b < kBatch; ++b) {
      c.clear(), local.clear();
      for (size_t j = 0; j < kAgents; ++j) {
        const size_t i = b * kAgents + j;
        if (x.alive[i] != 0.0f) c.push_back(x.c[i]), local.push_back(x.local[i]);
      }
      if (c.empty()) continue;
      benchmark::DoNotOptimize(
          test_support::solve_credit_lp_glpk(rho, c, local, x.team[b]).objective);
    }
  }
  st.SetItemsProcessed(st.iterations() * static_cast<int64_t>(kBatch));
  st.SetLabel("transitions (256 x 7 agents per batch)");
}
BENCHMARK(BM_CreditGlpkReference)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
