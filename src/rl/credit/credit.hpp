// Hybrid credit allocation (paper Section 3.5, Eq. 7-8; DESIGN.md section 5):
// splits each transition's team reward r_tot among its alive agents. Torch-free.
//
// Problem as implemented, per transition b (A = the alive agents, m_{b,n} = 1;
// a dead agent gets r_n = 0 and is outside the budget):
//   (C1) min_r  sum_{n in A} f_n(r_n),   f_n(r) = |r - c_n| + rho |r - R_n|
//   (C2) s.t.   sum_{n in A} r_n = r_tot
// with c_n = Q_n(o_n, a_n) - gamma V_n(o'_n), the reward that would make agent n's
// utility consistent with its TD target (Eq. 8's |Q_n - (r_n + gamma V_n)|; the
// caller computes it), R_n the agent's local reward and rho > 0 the weight of the
// local term.
//
// Lagrangian relaxation of C2 with multiplier lambda:
//   L(r, lambda) = sum_{n in A} [f_n(r_n) - lambda r_n] + lambda r_tot.
// (C3) Subproblem n: r_n(lambda) = argmin_r f_n(r) - lambda r (closed form). With
// lo_n = min(c_n, R_n) and hi_n = max(c_n, R_n), f_n is convex piecewise linear with
// slope -(1+rho) below lo_n, s_n between lo_n and hi_n, +(1+rho) above hi_n, where
//   s_n = 1 - rho  if c_n < R_n   (moving up from c_n towards R_n costs 1, saves rho)
//   s_n = rho - 1  if R_n < c_n   (moving up from R_n towards c_n costs rho, saves 1)
// so s_n = +k or -k with k = |1 - rho|, and the subproblem's solution set is
//   lambda = -(1+rho):          (-inf, lo_n]
//   -(1+rho) < lambda < s_n:    {lo_n}
//   lambda = s_n:               [lo_n, hi_n]      (tie: every point is a minimizer)
//   s_n < lambda < 1+rho:       {hi_n}
//   lambda = 1+rho:             [hi_n, +inf)
//   |lambda| > 1+rho:           empty (the dual function is -inf there)
// c_n == R_n: a single kink, lo_n = hi_n = c_n for every |lambda| < 1+rho.
// (C4) Master: the supply S(lambda) = sum_{n in A} r_n(lambda) is a monotone
// set-valued map, and the dual optimum lambda* is where r_tot lies in
// S(lambda*) = [S-(lambda*), S+(lambda*)]. Between two kink slopes S is a single value
// equal to the touching ends of its neighbours' intervals, so lambda* can be taken
// in the finite candidate set Lambda = sorted unique {-(1+rho), -k, +k, 1+rho}
// (4 values; 3 when rho = 1, all agents sharing rho). One master iteration
// evaluates every subproblem at a candidate lambda_j (its cut: S-(lambda_j),
// S+(lambda_j)) and bisects the candidate index: r_tot < S- means lambda* below
// lambda_j, r_tot > S+ above it, otherwise lambda* = lambda_j. The bracket shrinks
// to one candidate in at most 2 iterations. If max_iterations stops it earlier,
// the lowest candidate of the bracket is used and the residual says how far the
// budget is off.
// (C5) Primal recovery at lambda*, each agent's solution interval [l_n, u_n]:
//   |lambda*| < 1+rho (finite intervals): D = r_tot - sum l_n, W = sum (u_n - l_n),
//       r_n = l_n + t (u_n - l_n), t = clamp(D / W, 0, 1), with t = 1 (r_n = u_n
//       exactly) when r_tot >= sum u_n and t = 0 (r_n = l_n) when r_tot <= sum l_n:
//       every tied agent moves the same fraction of its interval, so ties are split
//       in proportion to |c_n - R_n|;
//   lambda* = 1+rho (r_tot above sum hi_n):  r_n = hi_n + max(D, 0) / |A|, D = r_tot - sum hi_n;
//   lambda* = -(1+rho) (r_tot below sum lo_n): r_n = lo_n + min(D, 0) / |A|, D = r_tot - sum lo_n:
//       each unit of that excess costs 1+rho whoever takes it, so it is split equally.
// Every r_n is a minimizer of its subproblem at lambda* and the budget balances,
// so r is an optimum of C1-C2 (LP duality); the LP can have many optima, this is
// the one the split rules above pick.
//
// What the weight does (the allocation depends on rho only through sign(rho - 1)):
//   rho < 1: the value term leads. If sum c_n = r_tot then r = c. Otherwise the
//       imbalance first moves the agents whose R_n lies on its side from c_n
//       towards R_n, then everybody beyond max/min(c_n, R_n) equally.
//   rho > 1: the local reward leads. If sum R_n = r_tot then r = R. Otherwise the
//       imbalance first goes to the agents whose c_n lies on its side (from R_n
//       towards c_n), then equally; every r_n - R_n has the sign of
//       r_tot - sum R_n and sum |r_n - R_n| = |r_tot - sum R_n|.
//   rho = 1: at lambda* = 0 every agent is tied over [lo_n, hi_n] (all such points
//       cost the same); the proportional split picks one.
//   c_n == R_n: the agent keeps r_n = c_n unless the imbalance exceeds what the
//       others can absorb within their intervals; then it takes its equal share.
//
// Arithmetic is in double for both element types; float outputs carry float
// rounding (about 6e-8 relative per value), which the reported residual includes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace coadm::rl {

struct CreditOptions {
  // Weight of the local-reward term of Eq. 8, > 0. Only its side of 1 changes the
  // allocation (see above); 2 lets the local rewards lead while the critic is still
  // poor and only decides who absorbs the budget imbalance (any value > 1 gives the
  // same allocation; 2 is safely away from the fully tied rho = 1).
  double rho = 2.0;
  // Master iterations per transition, >= 1. The master needs at most 2 (4
  // candidates); a smaller limit leaves a nonzero residual where it binds.
  int max_iterations = 8;
};

// Input views over a batch of B transitions of n agents, row-major.
template <typename T>
struct CreditBatch {
  size_t agents = 0;                // n >= 1
  std::span<const T> value_reward;  // c (B x n): Q_n(o_n, a_n) - gamma V_n(o'_n)
  std::span<const T> local_reward;  // R (B x n): each agent's own reward
  std::span<const T> team_reward;   // r_tot (B); B = its size
  std::span<const T> alive;         // m (B x n), 0 or 1; empty: everybody alive
};

// Output views: reward is required, the per-transition statistics are optional.
template <typename T>
struct CreditResult {
  std::span<T> reward;            // r (B x n); 0 for dead agents
  std::span<int32_t> iterations;  // (B) master iterations (0 with nobody alive), or empty
  std::span<double> residual;     // (B) r_tot - sum_{n in A} r_n (as stored), or empty
};

// Solves C1-C2 for every transition of a batch. Reuses its workspace: after the
// first call with the largest n, allocate() does not allocate. Not thread-safe:
// one allocator per thread.
class CreditAllocator {
 public:
  // Throws UserError when rho is not a finite number > 0 or max_iterations < 1.
  explicit CreditAllocator(const CreditOptions& options = {});
  const CreditOptions& options() const { return opt_; }

  // Throws UserError, before writing anything, when a size does not match
  // (B x n, B, or empty where allowed), n is 0, an alive agent's c_n or R_n or a
  // team reward is not finite, or a mask value is not 0 or 1. Dead agents' c_n and
  // R_n are not read. With nobody alive r_tot cannot be balanced: the residual is
  // r_tot and the iterations 0.
  void allocate(const CreditBatch<float>& in, const CreditResult<float>& out);
  void allocate(const CreditBatch<double>& in, const CreditResult<double>& out);

 private:
  template <typename T>
  void allocate_impl(const CreditBatch<T>& in, const CreditResult<T>& out);

  CreditOptions opt_;
  // Workspace (n each): the alive agents' lo_n, hi_n, the sign of s_n and their index.
  std::vector<double> lo_, hi_;
  std::vector<int8_t> slope_sign_;
  std::vector<uint32_t> index_;
};

}  // namespace coadm::rl
