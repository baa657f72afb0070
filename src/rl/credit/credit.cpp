#include "rl/credit/credit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace coadm::rl {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void check_size(const char* name, size_t got, size_t want, size_t batch, size_t agents,
                bool per_agent) {
  if (got == want) return;
  throw UserError(
      per_agent
          ? fmt::format("credit allocation: {} has {} values, expected batch {} x agents {} = {}",
                        name, got, batch, agents, want)
          : fmt::format("credit allocation: {} has {} values, expected batch {}", name, got,
                        batch));
}

template <typename T>
void check_finite(const char* name, T v, size_t b, size_t n) {
  if (!std::isfinite(v))
    throw UserError(
        fmt::format("credit allocation: {}[b={}, n={}] is not finite ({})", name, b, n, v));
}

}  // namespace

CreditAllocator::CreditAllocator(const CreditOptions& options) : opt_(options) {
  if (!(std::isfinite(opt_.rho) && opt_.rho > 0))
    throw UserError(
        fmt::format("credit allocation: rho must be a finite number > 0 (got {})", opt_.rho));
  if (opt_.max_iterations < 1)
    throw UserError(fmt::format("credit allocation: max_iterations must be >= 1 (got {})",
                                opt_.max_iterations));
}

void CreditAllocator::allocate(const CreditBatch<float>& in, const CreditResult<float>& out) {
  allocate_impl(in, out);
}
void CreditAllocator::allocate(const CreditBatch<double>& in, const CreditResult<double>& out) {
  allocate_impl(in, out);
}

template <typename T>
void CreditAllocator::allocate_impl(const CreditBatch<T>& in, const CreditResult<T>& out) {
  const size_t n = in.agents;
  const size_t batch = in.team_reward.size();
  if (n == 0) throw UserError("credit allocation: agents must be >= 1 (got 0)");
  const size_t bn = batch * n;

  // Validate every size and value before anything is written.
  check_size("value_reward", in.value_reward.size(), bn, batch, n, true);
  check_size("local_reward", in.local_reward.size(), bn, batch, n, true);
  if (!in.alive.empty()) check_size("alive", in.alive.size(), bn, batch, n, true);
  check_size("reward (output)", out.reward.size(), bn, batch, n, true);
  if (!out.iterations.empty())
    check_size("iterations (output)", out.iterations.size(), batch, batch, n, false);
  if (!out.residual.empty())
    check_size("residual (output)", out.residual.size(), batch, batch, n, false);
  for (size_t b = 0; b < batch; ++b) {
    if (!std::isfinite(in.team_reward[b]))
      throw UserError(fmt::format("credit allocation: team_reward[b={}] is not finite ({})", b,
                                  in.team_reward[b]));
    for (size_t j = 0; j < n; ++j) {
      const size_t i = b * n + j;
      if (!in.alive.empty()) {
        const T m = in.alive[i];
        if (m != T(0) && m != T(1))
          throw UserError(
              fmt::format("credit allocation: alive[b={}, n={}] = {}, expected 0 or 1", b, j, m));
        if (m == T(0)) continue;
      }
      check_finite("value_reward", in.value_reward[i], b, j);
      check_finite("local_reward", in.local_reward[i], b, j);
    }
  }

  // Workspace: grows to the largest n once, then reused.
  lo_.resize(n);
  hi_.resize(n);
  slope_sign_.resize(n);
  index_.resize(n);

  // (C4) Candidate multipliers, ascending: -(1+rho), -k, +k, 1+rho (k = 0 merges the middle
  // two). The master only needs their order and, for the middle ones, which slope s_n they
  // equal: cand_sign -1 (lambda = -k), +1 (lambda = +k), 0 (lambda = 0 = both, k = 0); the
  // edges are candidates 0 and n_cand - 1.
  const double rho = opt_.rho;
  const double k = std::abs(1.0 - rho);
  int8_t cand_sign[4] = {0, -1, 1, 0};
  int n_cand = 4;
  if (k == 0.0) cand_sign[1] = 0, cand_sign[2] = 0, n_cand = 3;
  // s_n = +k when (c_n < R_n) == (rho < 1), else -k (C3).
  const bool rho_below_one = rho < 1.0;

  for (size_t b = 0; b < batch; ++b) {
    const size_t row = b * n;
    const double r_tot = static_cast<double>(in.team_reward[b]);

    // (C3) Gather the alive agents' kinks and slope signs.
    size_t na = 0;
    for (size_t j = 0; j < n; ++j) {
      if (!in.alive.empty() && in.alive[row + j] == T(0)) continue;
      const double c = static_cast<double>(in.value_reward[row + j]);
      const double r = static_cast<double>(in.local_reward[row + j]);
      lo_[na] = std::min(c, r);
      hi_[na] = std::max(c, r);
      slope_sign_[na] = ((c < r) == rho_below_one) ? int8_t{1} : int8_t{-1};
      index_[na] = static_cast<uint32_t>(j);
      ++na;
    }
    for (size_t j = 0; j < n; ++j) out.reward[row + j] = T(0);
    if (na == 0) {
      if (!out.iterations.empty()) out.iterations[b] = 0;
      if (!out.residual.empty()) out.residual[b] = r_tot;
      continue;
    }

    // Solution interval [l, u] of subproblem a at candidate ci (finite candidates only).
    auto interval = [&](size_t a, int ci, double& l, double& u) {
      const int s = slope_sign_[a];
      const int cs = cand_sign[ci];
      if (cs == 0 || cs == s) {  // lambda == s_n: tied over [lo, hi]
        l = lo_[a], u = hi_[a];
      } else if (cs < s) {  // lambda = -k < s_n = +k
        l = u = lo_[a];
      } else {  // lambda = +k > s_n = -k
        l = u = hi_[a];
      }
    };
    // Sums of the lower and upper ends of the subproblem solutions at candidate ci.
    auto supply = [&](int ci, double& s_lo, double& s_hi) {
      s_lo = 0.0, s_hi = 0.0;
      if (ci == 0) {
        for (size_t a = 0; a < na; ++a) s_hi += lo_[a];
        s_lo = -kInf;
      } else if (ci == n_cand - 1) {
        for (size_t a = 0; a < na; ++a) s_lo += hi_[a];
        s_hi = kInf;
      } else {
        for (size_t a = 0; a < na; ++a) {
          double l, u;
          interval(a, ci, l, u);
          s_lo += l, s_hi += u;
        }
      }
    };

    // (C4) Master: bisection over the candidate index; lambda* is among candidates lo_i..hi_i.
    int lo_i = 0, hi_i = n_cand - 1, iters = 0;
    while (lo_i < hi_i && iters < opt_.max_iterations) {
      const int mid = (lo_i + hi_i) / 2;
      ++iters;
      double s_lo, s_hi;
      supply(mid, s_lo, s_hi);
      if (r_tot < s_lo) {
        hi_i = mid - 1;
      } else if (r_tot > s_hi) {
        lo_i = mid + 1;
      } else {
        lo_i = hi_i = mid;
      }
    }
    const int star = lo_i;  // the lowest candidate of the bracket (the answer once it has shrunk)

    // (C5) Primal recovery at lambda* = candidate star.
    double sum_r = 0.0;
    if (star == 0 || star == n_cand - 1) {
      const bool top = star == n_cand - 1;
      double base = 0.0;
      for (size_t a = 0; a < na; ++a) base += top ? hi_[a] : lo_[a];
      const double d = top ? std::max(r_tot - base, 0.0) : std::min(r_tot - base, 0.0);
      const double share = d / static_cast<double>(na);
      for (size_t a = 0; a < na; ++a) {
        const T v = static_cast<T>((top ? hi_[a] : lo_[a]) + share);
        out.reward[row + index_[a]] = v;
        sum_r += static_cast<double>(v);
      }
    } else {
      double s_lo = 0.0, s_hi = 0.0, width = 0.0;
      for (size_t a = 0; a < na; ++a) {
        double l, u;
        interval(a, star, l, u);
        s_lo += l, s_hi += u, width += u - l;
      }
      // The ends exactly (r_tot == sum c_n gives r = c bit for bit), else the same fraction.
      const double t = r_tot >= s_hi ? 1.0 : r_tot <= s_lo ? 0.0 : (r_tot - s_lo) / width;
      for (size_t a = 0; a < na; ++a) {
        double l, u;
        interval(a, star, l, u);
        const double v = t == 1.0 ? u : t == 0.0 ? l : l + t * (u - l);
        out.reward[row + index_[a]] = static_cast<T>(v);
        sum_r += static_cast<double>(static_cast<T>(v));
      }
    }
    if (!out.iterations.empty()) out.iterations[b] = iters;
    if (!out.residual.empty()) out.residual[b] = r_tot - sum_r;
  }
}

}  // namespace coadm::rl
