// Hybrid credit allocation (src/rl/credit/credit.hpp): budget balance, optimality
// against GLPK's simplex on the same LP, the iteration limit, the constructed cases
// of the paper's intent (a crash or a formation break earns less), the two regimes
// of rho, hand-computed values and input validation.
#include "rl/credit/credit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "rl/credit/credit_lp_glpk.hpp"
#include "support/count_allocations.hpp"

namespace {

using coadm::UserError;
using coadm::rl::CreditAllocator;
using coadm::rl::CreditBatch;
using coadm::rl::CreditOptions;
using coadm::rl::CreditResult;
using coadm::test_support::credit_objective;
using coadm::test_support::solve_credit_lp_glpk;

// A batch of B transitions x n agents and the allocator's outputs.
template <typename T>
struct Batch {
  size_t b = 0, n = 0;
  std::vector<T> c, local, team, alive;  // alive empty: everybody alive
  std::vector<T> r;
  std::vector<int32_t> iters;
  std::vector<double> residual;

  Batch(size_t b_, size_t n_)
      : b(b_), n(n_), c(b_ * n_), local(b_ * n_), team(b_), alive(b_ * n_, T(1)) {}
  void run(CreditAllocator& alloc) {
    r.assign(b * n, T(-777));
    iters.assign(b, -1);
    residual.assign(b, -777.0);
    alloc.allocate(CreditBatch<T>{n, c, local, team, alive}, CreditResult<T>{r, iters, residual});
  }
  bool is_alive(size_t t, size_t j) const { return alive.empty() || alive[t * n + j] != T(0); }
  // The alive agents' values of transition t.
  std::vector<double> gather(const std::vector<T>& v, size_t t) const {
    std::vector<double> out;
    for (size_t j = 0; j < n; ++j)
      if (is_alive(t, j)) out.push_back(static_cast<double>(v[t * n + j]));
    return out;
  }
  double budget_gap(size_t t) const {  // r_tot - sum of the alive agents' r_n
    double s = 0.0;
    for (size_t j = 0; j < n; ++j)
      if (is_alive(t, j)) s += static_cast<double>(r[t * n + j]);
    return static_cast<double>(team[t]) - s;
  }
};

// Random instances covering the regimes: generic values, ties c == R, coinciding
// kinks across agents (integers), dead agents, and team rewards near sum c, near
// sum R, and far outside [sum lo, sum hi].
template <typename T>
Batch<T> random_batch(std::mt19937_64& rng, size_t b, size_t n, double p_dead) {
  Batch<T> x(b, n);
  std::uniform_real_distribution<double> u(-10.0, 10.0), unit(0.0, 1.0);
  std::uniform_int_distribution<int> small(-3, 3), mode(0, 5);
  for (size_t t = 0; t < b; ++t) {
    const bool integers = unit(rng) < 0.25;
    double sum_c = 0, sum_r = 0;
    for (size_t j = 0; j < n; ++j) {
      const size_t i = t * n + j;
      double c = integers ? small(rng) : u(rng);
      double r = integers ? small(rng) : u(rng);
      if (unit(rng) < 0.15) r = c;  // single kink
      x.c[i] = static_cast<T>(c);
      x.local[i] = static_cast<T>(r);
      x.alive[i] = unit(rng) < p_dead ? T(0) : T(1);
      if (x.alive[i] != T(0)) sum_c += c, sum_r += r;
    }
    double team = 0;
    switch (mode(rng)) {
      case 0:
        team = sum_c;
        break;
      case 1:
        team = sum_r;
        break;
      case 2:
        team = sum_c + u(rng);
        break;
      case 3:
        team = sum_r + u(rng);
        break;
      case 4:
        team = 10.0 * u(rng);
        break;
      default:
        team = integers ? small(rng) : u(rng);
    }
    x.team[t] = static_cast<T>(team);
  }
  return x;
}

bool any_alive(const Batch<double>& x, size_t t) {
  for (size_t j = 0; j < x.n; ++j)
    if (x.is_alive(t, j)) return true;
  return false;
}

// ---------------------------------------------------------------------------
// Hand-computed cases (C3-C5 worked by hand).

// rho = 2, c = (1, 3, 0), R = (2, 1, 0): candidates -3, -1, 1, 3. r_tot = 5: at
// lambda = -1 the supply is [2, 3], at lambda = 1 it is [3, 5] (agent 2 tied over
// [1, 3]), so r = (2, 3, 0) after 2 iterations; objective 1 + 2 * 2 = 5.
TEST(CreditAllocation, HandComputedThreeAgentsRhoTwo) {
  CreditAllocator alloc({.rho = 2.0});
  Batch<double> x(2, 3);
  x.c = {1, 3, 0, 1, 3, 0};
  x.local = {2, 1, 0, 2, 1, 0};
  x.team = {5, 7};
  x.run(alloc);
  EXPECT_DOUBLE_EQ(x.r[0], 2.0);
  EXPECT_DOUBLE_EQ(x.r[1], 3.0);
  EXPECT_DOUBLE_EQ(x.r[2], 0.0);
  EXPECT_EQ(x.iters[0], 2);
  EXPECT_DOUBLE_EQ(x.residual[0], 0.0);
  // r_tot = 7 exceeds sum hi = 5: lambda* = 1 + rho, the 2 left over split equally.
  EXPECT_NEAR(x.r[3], 2.0 + 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(x.r[4], 3.0 + 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(x.r[5], 2.0 / 3.0, 1e-12);
  EXPECT_EQ(x.iters[1], 2);
  EXPECT_NEAR(x.residual[1], 0.0, 1e-12);
  // Objectives by hand, and GLPK agrees they are optimal.
  const std::vector<double> c = {1, 3, 0}, local = {2, 1, 0};
  EXPECT_NEAR(credit_objective(2.0, c, local, std::vector<double>(x.r.begin(), x.r.begin() + 3)),
              5.0, 1e-12);
  EXPECT_NEAR(credit_objective(2.0, c, local, std::vector<double>(x.r.begin() + 3, x.r.end())),
              11.0, 1e-12);
  EXPECT_NEAR(solve_credit_lp_glpk(2.0, c, local, 5.0).objective, 5.0, 1e-9);
  EXPECT_NEAR(solve_credit_lp_glpk(2.0, c, local, 7.0).objective, 11.0, 1e-9);
}

// The swarm-level surplus of the team reward (sim::TeamTerm) is what the
// allocation splits: three UAVs each earn R_n = 1 on their own; their critics
// rate them c = (0.2, 1.5, 1.0). A swarm penalty of -0.6 (r_tot = 2.4, a broken
// formation) goes to UAV 0 alone, the one its critic rates below its own
// reward: at lambda* = -1 = s_0 it is tied over [0.2, 1], the others sit at
// their kinks, so r = (0.4, 1, 1). A swarm bonus of +0.3 (r_tot = 3.3) goes to
// UAV 1 alone, the one rated above its reward: r = (1, 1.3, 1). Returning the
// local rewards would break the budget and both expectations.
TEST(CreditAllocation, SwarmSurplusFollowsTheCriticsEvaluations) {
  CreditAllocator alloc({.rho = 2.0});
  Batch<double> x(2, 3);
  x.c = {0.2, 1.5, 1.0, 0.2, 1.5, 1.0};
  x.local = {1, 1, 1, 1, 1, 1};
  x.team = {2.4, 3.3};
  x.run(alloc);
  EXPECT_NEAR(x.r[0], 0.4, 1e-12);
  EXPECT_NEAR(x.r[1], 1.0, 1e-12);
  EXPECT_NEAR(x.r[2], 1.0, 1e-12);
  EXPECT_NEAR(x.r[3], 1.0, 1e-12);
  EXPECT_NEAR(x.r[4], 1.3, 1e-12);
  EXPECT_NEAR(x.r[5], 1.0, 1e-12);
  for (size_t t = 0; t < 2; ++t) EXPECT_NEAR(x.budget_gap(t), 0.0, 1e-12);
  // Optimal: GLPK's simplex on the same LP reaches the same objective.
  const std::vector<double> c = {0.2, 1.5, 1.0}, local = {1, 1, 1};
  for (size_t t = 0; t < 2; ++t) {
    const std::vector<double> r(x.r.begin() + static_cast<std::ptrdiff_t>(3 * t),
                                x.r.begin() + static_cast<std::ptrdiff_t>(3 * t + 3));
    EXPECT_NEAR(credit_objective(2.0, c, local, r), solve_credit_lp_glpk(2.0, c, local, x.team[t]).objective, 1e-9);
  }
  const std::vector<double> by_hand = {0.4, 1.0, 1.0};
  EXPECT_NEAR(credit_objective(2.0, c, local, by_hand), 0.2 + 2 * 0.6 + 0.5, 1e-12);
}

// rho = 0.5, same agents, r_tot = 4.5: sum c = 4, so lambda* = +k = 0.5 where agent 1
// (c = 1 < R = 2) is tied over [1, 2]: r = (1.5, 3, 0), objective 0.5 + 0.5 * 2.5.
TEST(CreditAllocation, HandComputedThreeAgentsRhoHalf) {
  CreditAllocator alloc({.rho = 0.5});
  Batch<double> x(1, 3);
  x.c = {1, 3, 0};
  x.local = {2, 1, 0};
  x.team = {4.5};
  x.run(alloc);
  EXPECT_DOUBLE_EQ(x.r[0], 1.5);
  EXPECT_DOUBLE_EQ(x.r[1], 3.0);
  EXPECT_DOUBLE_EQ(x.r[2], 0.0);
  EXPECT_NEAR(credit_objective(0.5, x.c, x.local, x.r), 1.75, 1e-12);
  EXPECT_NEAR(solve_credit_lp_glpk(0.5, x.c, x.local, 4.5).objective, 1.75, 1e-9);
}

// rho = 1, c = (0, 0), R = (2, 4), r_tot = 3: both tied at lambda = 0 over [0, 2] and
// [0, 4]; the proportional split moves both half way: r = (1, 2), objective 6 (every
// feasible point inside the box costs 6).
TEST(CreditAllocation, HandComputedTwoAgentsRhoOneSplitsTiesProportionally) {
  CreditAllocator alloc({.rho = 1.0});
  Batch<double> x(1, 2);
  x.c = {0, 0};
  x.local = {2, 4};
  x.team = {3};
  x.run(alloc);
  EXPECT_DOUBLE_EQ(x.r[0], 1.0);
  EXPECT_DOUBLE_EQ(x.r[1], 2.0);
  EXPECT_NEAR(credit_objective(1.0, x.c, x.local, x.r), 6.0, 1e-12);
}

// ---------------------------------------------------------------------------
// Budget balance, dead agents.

TEST(CreditAllocation, BudgetBalancesOnRandomBatchesWithDeadAgents) {
  std::mt19937_64 rng(11);
  int checked = 0, with_dead = 0;
  for (double rho : {0.3, 1.0, 3.0}) {
    CreditAllocator alloc({.rho = rho});
    for (size_t n : {1, 2, 3, 7, 16}) {
      Batch<double> x = random_batch<double>(rng, 500, n, 0.2);
      // Dead agents' inputs are not read: garbage there must not matter.
      for (size_t i = 0; i < x.c.size(); ++i)
        if (x.alive[i] == 0) x.c[i] = std::nan(""), x.local[i] = 1e300;
      x.run(alloc);
      for (size_t t = 0; t < x.b; ++t) {
        for (size_t j = 0; j < n; ++j)
          if (!x.is_alive(t, j)) {
            EXPECT_EQ(x.r[t * n + j], 0.0) << "dead agent got a reward";
          }
        if (!any_alive(x, t)) continue;
        with_dead += x.gather(x.c, t).size() < n;
        ++checked;
        EXPECT_LE(std::abs(x.budget_gap(t)), 1e-6) << "rho " << rho << " n " << n << " t " << t;
        EXPECT_NEAR(x.residual[t], x.budget_gap(t), 1e-12)
            << "reported residual is not the budget gap";
      }
    }
  }
  EXPECT_GT(checked, 6000);
  EXPECT_GT(with_dead, 2000);
}

// Float in and out: balanced up to float rounding of the stored values.
TEST(CreditAllocation, FloatBudgetBalancesUpToRounding) {
  std::mt19937_64 rng(12);
  CreditAllocator alloc;
  Batch<float> x = random_batch<float>(rng, 2000, 7, 0.15);
  x.run(alloc);
  for (size_t t = 0; t < x.b; ++t) {
    double mag = 0.0;
    bool alive = false;
    for (size_t j = 0; j < x.n; ++j)
      if (x.is_alive(t, j)) mag += std::abs(static_cast<double>(x.r[t * x.n + j])), alive = true;
    if (!alive) continue;
    EXPECT_LE(std::abs(x.budget_gap(t)), 1e-6 * (1.0 + mag)) << "t " << t;
    EXPECT_NEAR(x.residual[t], x.budget_gap(t), 1e-9);
  }
}

// The float path is the double path rounded.
TEST(CreditAllocation, FloatMatchesDouble) {
  std::mt19937_64 rng(13);
  Batch<float> xf = random_batch<float>(rng, 1000, 5, 0.1);
  Batch<double> xd(xf.b, xf.n);
  auto widen = [](const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); };
  xd.c = widen(xf.c), xd.local = widen(xf.local), xd.team = widen(xf.team),
  xd.alive = widen(xf.alive);
  CreditAllocator alloc({.rho = 0.7});
  xf.run(alloc);
  xd.run(alloc);
  for (size_t i = 0; i < xf.r.size(); ++i) EXPECT_EQ(xf.r[i], static_cast<float>(xd.r[i])) << i;
  EXPECT_EQ(xf.iters, xd.iters);
}

TEST(CreditAllocation, NobodyAliveLeavesTheTeamRewardAsResidual) {
  CreditAllocator alloc;
  Batch<double> x(2, 3);
  x.c = {1, 2, 3, 1, 2, 3};
  x.local = {1, 2, 3, 1, 2, 3};
  x.team = {4.0, 6.0};
  x.alive = {0, 0, 0, 1, 0, 1};
  x.run(alloc);
  EXPECT_EQ(x.r[0], 0.0);
  EXPECT_EQ(x.r[1], 0.0);
  EXPECT_EQ(x.r[2], 0.0);
  EXPECT_EQ(x.iters[0], 0);
  EXPECT_EQ(x.residual[0], 4.0);
  // Second transition: agents 0 and 2 share 6 (rho = 2: r = R shifted, c = R here).
  EXPECT_DOUBLE_EQ(x.r[3] + x.r[5], 6.0);
  EXPECT_EQ(x.r[4], 0.0);
  EXPECT_DOUBLE_EQ(x.r[3], 2.0);
  EXPECT_DOUBLE_EQ(x.r[5], 4.0);
}

// ---------------------------------------------------------------------------
// Optimality against GLPK.

TEST(CreditAllocation, MatchesGlpkOptimumOnRandomInstances) {
  std::mt19937_64 rng(21);
  int compared = 0;
  for (double rho : {0.1, 0.5, 0.99, 1.0, 1.01, 2.0, 10.0}) {
    CreditAllocator alloc({.rho = rho});
    for (size_t n : {1, 2, 3, 5, 9}) {
      Batch<double> x = random_batch<double>(rng, 120, n, 0.15);
      x.run(alloc);
      for (size_t t = 0; t < x.b; ++t) {
        if (!any_alive(x, t)) continue;
        const std::vector<double> c = x.gather(x.c, t), local = x.gather(x.local, t),
                                  r = x.gather(x.r, t);
        const auto ref = solve_credit_lp_glpk(rho, c, local, x.team[t]);
        const double ours = credit_objective(rho, c, local, r);
        const double tol = 1e-7 * (1.0 + std::abs(ref.objective));
        EXPECT_NEAR(ours, ref.objective, tol) << "rho " << rho << " n " << n << " t " << t;
        // The reference itself is feasible and its objective is what it reports.
        EXPECT_NEAR(credit_objective(rho, c, local, ref.reward), ref.objective, tol);
        EXPECT_NEAR(std::accumulate(ref.reward.begin(), ref.reward.end(), 0.0), x.team[t], 1e-7);
        // Ours is feasible.
        EXPECT_LE(std::abs(x.budget_gap(t)), 1e-9);
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 3500);
}

// A perturbed solution is never better than ours (ours is a local, hence global, optimum).
TEST(CreditAllocation, NoBudgetPreservingMoveImproves) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> step(-0.5, 0.5);
  CreditAllocator alloc({.rho = 1.7});
  Batch<double> x = random_batch<double>(rng, 300, 4, 0.0);
  x.run(alloc);
  for (size_t t = 0; t < x.b; ++t) {
    const std::vector<double> c = x.gather(x.c, t), local = x.gather(x.local, t),
                              r = x.gather(x.r, t);
    const double f = credit_objective(1.7, c, local, r);
    for (size_t i = 0; i < 4; ++i)
      for (size_t j = 0; j < 4; ++j) {
        if (i == j) continue;
        std::vector<double> q = r;
        const double d = step(rng);
        q[i] += d, q[j] -= d;
        EXPECT_GE(credit_objective(1.7, c, local, q), f - 1e-9);
      }
  }
}

// ---------------------------------------------------------------------------
// Iteration limit.

TEST(CreditAllocation, StopsWithinItsIterationLimit) {
  std::mt19937_64 rng(31);
  Batch<double> x = random_batch<double>(rng, 3000, 7, 0.1);
  // Default limit: the master never needs more than 2 iterations (4 candidates).
  CreditAllocator full;
  x.run(full);
  for (size_t t = 0; t < x.b; ++t) {
    EXPECT_LE(x.iters[t], 2);
    EXPECT_LE(x.iters[t], full.options().max_iterations);
    if (any_alive(x, t)) {
      EXPECT_GE(x.iters[t], 1);
    }
  }
  // A limit of 1 binds where lambda* is the top candidate: residual reported, not hidden.
  CreditAllocator one({.rho = 2.0, .max_iterations = 1});
  x.run(one);
  int unbalanced = 0;
  for (size_t t = 0; t < x.b; ++t) {
    EXPECT_LE(x.iters[t], 1);
    EXPECT_NEAR(x.residual[t], x.budget_gap(t), 1e-12);
    unbalanced += std::abs(x.residual[t]) > 1e-6;
  }
  EXPECT_GT(unbalanced, 100);
  // The hand case with r_tot = 7 needs lambda* = 3: after 1 iteration it stops at
  // lambda = 1 with r = hi = (2, 3, 0) and residual 2.
  Batch<double> h(1, 3);
  h.c = {1, 3, 0};
  h.local = {2, 1, 0};
  h.team = {7};
  h.run(one);
  EXPECT_EQ(h.iters[0], 1);
  EXPECT_DOUBLE_EQ(h.residual[0], 2.0);
  EXPECT_DOUBLE_EQ(h.r[0], 2.0);
  EXPECT_DOUBLE_EQ(h.r[1], 3.0);
  EXPECT_DOUBLE_EQ(h.r[2], 0.0);
}

// ---------------------------------------------------------------------------
// Constructed cases: what the allocation is for.

// Equal value rewards; agent 2 crashed (R = -100 crash penalty), the team reward
// contains it. It must get clearly less than its neighbours, for every rho.
TEST(CreditAllocation, CrashedAgentGetsLessThanItsNeighbours) {
  for (double rho : {0.25, 0.5, 1.0, 2.0, 10.0}) {
    CreditAllocator alloc({.rho = rho});
    Batch<double> x(2, 5);
    for (size_t t = 0; t < 2; ++t)
      for (size_t j = 0; j < 5; ++j) {
        x.c[t * 5 + j] = 0.3;
        x.local[t * 5 + j] = j == 2 ? -100.0 : 0.1;
      }
    x.team = {-99.6, -95.0};  // sum R; and a team bonus on top
    x.run(alloc);
    for (size_t t = 0; t < 2; ++t) {
      double neighbours = 1e300;
      for (size_t j = 0; j < 5; ++j)
        if (j != 2) neighbours = std::min(neighbours, x.r[t * 5 + j]);
      EXPECT_LT(x.r[t * 5 + 2], neighbours - 50.0) << "rho " << rho << " t " << t;
    }
  }
}

// Equal value rewards; agent 2 left the formation (lower local reward 0.2 against 1).
TEST(CreditAllocation, AgentLeavingTheFormationGetsLess) {
  for (double rho : {0.25, 0.5, 1.0, 2.0, 10.0}) {
    CreditAllocator alloc({.rho = rho});
    Batch<double> x(2, 4);
    for (size_t t = 0; t < 2; ++t)
      for (size_t j = 0; j < 4; ++j) {
        x.c[t * 4 + j] = 0.5;
        x.local[t * 4 + j] = j == 2 ? 0.2 : 1.0;
      }
    x.team = {3.2, 4.2};  // sum R; sum R + 1
    x.run(alloc);
    for (size_t t = 0; t < 2; ++t)
      for (size_t j = 0; j < 4; ++j)
        if (j != 2) {
          EXPECT_LT(x.r[t * 4 + 2] + 0.2, x.r[t * 4 + j]) << "rho " << rho << " t " << t;
        }
  }
}

// rho > 1: r tracks R, shifted to balance the budget.
TEST(CreditAllocation, LargeRhoTracksLocalRewardShiftedToBalance) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  CreditAllocator big({.rho = 1000.0}), mild({.rho = 1.5});
  Batch<double> x(400, 6);
  for (size_t i = 0; i < x.c.size(); ++i) x.c[i] = u(rng), x.local[i] = u(rng);
  for (size_t t = 0; t < x.b; ++t) {
    double sum_r = 0;
    for (size_t j = 0; j < x.n; ++j) sum_r += x.local[t * x.n + j];
    x.team[t] = t % 4 == 0 ? sum_r : sum_r + 3.0 * u(rng);
  }
  x.run(big);
  const std::vector<double> r_big = x.r;
  for (size_t t = 0; t < x.b; ++t) {
    double sum_local = 0, dev = 0;
    for (size_t j = 0; j < x.n; ++j) sum_local += x.local[t * x.n + j];
    const double gap = x.team[t] - sum_local;
    for (size_t j = 0; j < x.n; ++j) {
      const double d = x.r[t * x.n + j] - x.local[t * x.n + j];
      if (t % 4 == 0) {
        EXPECT_EQ(d, 0.0) << "balanced local rewards must be kept";
      }
      EXPECT_GE(d * (gap >= 0 ? 1.0 : -1.0), -1e-12) << "moved against the imbalance";
      dev += std::abs(d);
    }
    EXPECT_NEAR(dev, std::abs(gap), 1e-9) << "local deviation beyond the imbalance";
  }
  // Any rho > 1 gives the same allocation.
  x.run(mild);
  for (size_t i = 0; i < x.r.size(); ++i) EXPECT_NEAR(x.r[i], r_big[i], 1e-12);

  // Uniform critics: the shift is uniform. c = R - 1 (critic says less): all of the
  // surplus 2.1 is beyond hi = R, split equally; c = R + 1: everybody tied over
  // [R, R + 1], moved 2.1 / 7 = 0.3 of the way.
  for (double offset : {-1.0, 1.0}) {
    Batch<double> y(1, 7);
    double sum_local = 0;
    for (size_t j = 0; j < 7; ++j)
      y.local[j] = u(rng), y.c[j] = y.local[j] + offset, sum_local += y.local[j];
    y.team = {sum_local + 2.1};
    y.run(big);
    for (size_t j = 0; j < 7; ++j)
      EXPECT_NEAR(y.r[j], y.local[j] + 0.3, 1e-12) << "offset " << offset;
  }
}

// rho < 1: r tracks c when the value rewards balance the budget.
TEST(CreditAllocation, SmallRhoTracksValueReward) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  CreditAllocator alloc({.rho = 0.2});
  Batch<double> x(200, 5);
  for (size_t i = 0; i < x.c.size(); ++i) x.c[i] = u(rng), x.local[i] = u(rng);
  for (size_t t = 0; t < x.b; ++t) {
    x.team[t] = 0;
    for (size_t j = 0; j < x.n; ++j) x.team[t] += x.c[t * x.n + j];
  }
  x.run(alloc);
  for (size_t i = 0; i < x.r.size(); ++i) EXPECT_EQ(x.r[i], x.c[i]);
}

// ---------------------------------------------------------------------------
// Workspace reuse and input validation.

TEST(CreditAllocation, DoesNotAllocateAfterTheFirstCall) {
  std::mt19937_64 rng(51);
  Batch<float> x = random_batch<float>(rng, 256, 7, 0.1);
  x.r.assign(x.b * x.n, 0.0f);
  x.iters.assign(x.b, 0);
  x.residual.assign(x.b, 0.0);
  CreditAllocator alloc;
  const CreditBatch<float> in{x.n, x.c, x.local, x.team, x.alive};
  const CreditResult<float> out{x.r, x.iters, x.residual};
  alloc.allocate(in, out);
  coadm::test_support::g_allocs = 0;
  coadm::test_support::g_count_allocs = true;
  for (int k = 0; k < 10; ++k) alloc.allocate(in, out);
  coadm::test_support::g_count_allocs = false;
  EXPECT_EQ(coadm::test_support::g_allocs.load(), 0);
}

::testing::AssertionResult Contains(const std::string& s, const std::string& sub) {
  if (s.find(sub) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << s << "' does not contain '" << sub << "'";
}

template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const UserError& e) {
    return e.what();
  }
  return "(no UserError)";
}

TEST(CreditAllocation, InvalidOptionsThrowClearErrors) {
  EXPECT_TRUE(Contains(message_of([] { CreditAllocator a({.rho = 0.0}); }),
                       "rho must be a finite number > 0 (got 0)"));
  EXPECT_TRUE(Contains(message_of([] { CreditAllocator a({.rho = -1.5}); }),
                       "rho must be a finite number > 0 (got -1.5)"));
  EXPECT_TRUE(
      Contains(message_of([] { CreditAllocator a({.rho = std::nan("")}); }), "rho must be"));
  EXPECT_TRUE(Contains(message_of([] { CreditAllocator a({.rho = 2.0, .max_iterations = 0}); }),
                       "max_iterations must be >= 1 (got 0)"));
}

TEST(CreditAllocation, InvalidInputThrowsClearErrorsBeforeWriting) {
  CreditAllocator alloc;
  const std::vector<double> c(6, 1.0), local(6, 0.5), team(2, 3.0), alive(6, 1.0);
  std::vector<double> r(6, -7.0), res(2, -7.0);
  std::vector<int32_t> it(2, -7);
  auto call = [&](CreditBatch<double> in, CreditResult<double> out) {
    return message_of([&] { alloc.allocate(in, out); });
  };
  const std::span<const double> c5(c.data(), 5);
  EXPECT_TRUE(
      Contains(call({3, c5, local, team, alive}, {r, it, res}),
               "credit allocation: value_reward has 5 values, expected batch 2 x agents 3 = 6"));
  EXPECT_TRUE(
      Contains(call({3, c, std::span<const double>(local.data(), 4), team, alive}, {r, it, res}),
               "local_reward has 4 values"));
  EXPECT_TRUE(
      Contains(call({3, c, local, team, std::span<const double>(alive.data(), 3)}, {r, it, res}),
               "alive has 3 values"));
  EXPECT_TRUE(Contains(call({3, c, local, team, alive}, {std::span<double>(r.data(), 5), it, res}),
                       "reward (output) has 5 values"));
  EXPECT_TRUE(Contains(call({3, c, local, team, alive}, {r, std::span<int32_t>(it.data(), 1), res}),
                       "iterations (output) has 1 values, expected batch 2"));
  EXPECT_TRUE(Contains(call({3, c, local, team, alive}, {r, it, std::span<double>(res.data(), 1)}),
                       "residual (output) has 1 values, expected batch 2"));
  EXPECT_TRUE(Contains(call({0, {}, {}, team, {}}, {{}, it, res}), "agents must be >= 1"));
  // Non-finite values of alive agents, a bad mask value.
  std::vector<double> bad_c = c, bad_team = team, bad_alive = alive;
  bad_c[5] = std::nan("");
  EXPECT_TRUE(Contains(call({3, bad_c, local, team, alive}, {r, it, res}),
                       "value_reward[b=1, n=2] is not finite (nan)"));
  bad_team[1] = INFINITY;
  EXPECT_TRUE(Contains(call({3, c, local, bad_team, alive}, {r, it, res}),
                       "team_reward[b=1] is not finite (inf)"));
  bad_alive[4] = 0.5;
  EXPECT_TRUE(Contains(call({3, c, local, team, bad_alive}, {r, it, res}),
                       "alive[b=1, n=1] = 0.5, expected 0 or 1"));
  // Nothing was written by any of the failed calls.
  for (double v : r) EXPECT_EQ(v, -7.0);
  for (double v : res) EXPECT_EQ(v, -7.0);
  for (int32_t v : it) EXPECT_EQ(v, -7);
  // The same NaN on a dead agent is not read.
  std::vector<double> dead = alive;
  dead[5] = 0.0;
  EXPECT_EQ(call({3, bad_c, local, team, dead}, {r, it, res}), "(no UserError)");
}

}  // namespace
