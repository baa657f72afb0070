#include "rl/learn/torch_common.hpp"

#include <exception>
#include <sstream>
#include <thread>

#include "core/error.hpp"
#include "rl/discrete_actions.hpp"

namespace coadm::rl {

torch::Device pick_device(const std::string& want) {
  if (want == "cpu") return torch::kCPU;
  if (want == "cuda") {
    if (!torch::cuda::is_available()) {
      throw UserError("device 'cuda' requested but no CUDA device is available to libtorch "
                      "(Debian's libtorch-dev is CPU-only); use --device cpu or auto");
    }
    return torch::kCUDA;
  }
  if (want == "auto") return torch::cuda::is_available() ? torch::Device(torch::kCUDA) : torch::Device(torch::kCPU);
  throw UserError("device '" + want + "': expected cpu, cuda or auto");
}

void set_requires_grad(torch::nn::Module& m, bool on) {
  for (auto& p : m.parameters()) p.set_requires_grad(on);
}

void set_learning_rate(torch::optim::Adam& opt, double lr) {
  for (auto& group : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
}

void copy_params(torch::nn::Module& dst, const torch::nn::Module& src) {
  torch::NoGradGuard g;
  auto d = dst.parameters();
  const auto s = src.parameters();
  for (size_t i = 0; i < d.size(); ++i) d[i].copy_(s[i]);
}

torch::Tensor BatchStager::tensor(std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(v.data(), shape, torch::kFloat32).to(dev_);
}

StagedBatch BatchStager::stage(std::span<const float> items, std::span<const float> weights,
                               const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                               bool action_index) {
  const SequenceLayout& L = L_;
  StagedBatch b;
  b.S = static_cast<int64_t>(weights.size());
  b.n = L.n;
  b.T = L.frames();
  b.B = L.burn_in;
  b.K = L.length;
  b.od = L.obs_dim;
  b.sd = L.state_dim;
  b.A = L.action_dim;
  b.H = L.hidden;
  COADM_CHECK(items.size() == weights.size() * L.size(), "Learner::update: batch sizes");
  const auto uT = static_cast<size_t>(b.T), uS = static_cast<size_t>(b.S), un = static_cast<size_t>(b.n),
             uA = static_cast<size_t>(b.A), od = static_cast<size_t>(b.od), sd = static_cast<size_t>(b.sd);
  obs_.resize(uT * uS * un * od);
  state_.resize(uT * uS * sd);
  act_.resize(uT * uS * un * uA);
  expert_.resize(L.expert ? uT * uS * un * uA : 0);
  rew_.resize(uT * uS * un);
  alive_.resize(uT * uS * un);
  frame_ok_.resize(uT * uS);
  step_ok_.resize(uT * uS);
  term_.resize(uT * uS);
  team_.resize(uT * uS);
  h0_.resize(uS * L.h0_size());
  index_.resize(action_index ? uT * uS * un : 0);
  for (size_t s = 0; s < uS; ++s) {
    const float* item = items.data() + s * L.size();
    std::copy_n(item, L.h0_size(), h0_.data() + s * L.h0_size());
    for (size_t t = 0; t < uT; ++t) {
      const float* f = item + L.frame_begin(static_cast<int>(t));
      const size_t ts = t * uS + s;
      const size_t on = un * od;
      obs_norm.normalize(std::span<const float>(f + L.obs_off(), on), std::span<float>(obs_.data() + ts * on, on));
      state_norm.normalize(std::span<const float>(f + L.state_off(), sd),
                           std::span<float>(state_.data() + ts * sd, sd));
      std::copy_n(f + L.action_off(), un * uA, act_.data() + ts * un * uA);
      if (L.expert) std::copy_n(f + L.expert_off(), un * uA, expert_.data() + ts * un * uA);
      std::copy_n(f + L.reward_off(), un, rew_.data() + ts * un);
      std::copy_n(f + L.alive_off(), un, alive_.data() + ts * un);
      frame_ok_[ts] = f[L.frame_ok_off()];
      step_ok_[ts] = f[L.step_ok_off()];
      term_[ts] = f[L.terminal_off()];
      team_[ts] = f[L.team_off()];
      if (action_index) {
        for (size_t i = 0; i < un; ++i) {
          index_[ts * un + i] = nearest_discrete_action(std::span<const float>(f + L.action_off() + i * uA, uA));
        }
      }
    }
  }
  isw_.assign(weights.begin(), weights.end());
  const int64_t T = b.T, S = b.S, n = b.n;
  b.obs = tensor(obs_, {T, S * n, b.od});
  b.state = tensor(state_, {T, S, b.sd});
  b.act = tensor(act_, {T, S * n, b.A});
  if (L.expert) b.expert = tensor(expert_, {T, S * n, b.A});
  b.rew = tensor(rew_, {T, S, n});
  b.alive = tensor(alive_, {T, S, n});
  b.frame_ok = tensor(frame_ok_, {T, S});
  b.step_ok = tensor(step_ok_, {T, S});
  b.term = tensor(term_, {T, S});
  b.team = tensor(team_, {T, S});
  b.h0 = tensor(h0_, {S * n, b.H});
  b.isw = tensor(isw_, {1, S});
  b.ids = torch::arange(n, torch::TensorOptions().dtype(torch::kInt64).device(dev_)).repeat({S});
  if (action_index) {
    b.action_index = torch::from_blob(index_.data(), {T, S * n}, torch::kInt64).to(dev_);
  }
  return b;
}

torch::Tensor unroll(const StagedBatch& b, bool no_grad, const UnrollStep& step) {
  torch::Tensor h = b.h0;
  {
    torch::NoGradGuard g;
    for (int64_t t = 0; t < b.B; ++t) {
      const auto [out, next] = step(b.obs[t], b.ids, h);
      const torch::Tensor k = b.keep(t);
      h = k * next + (1 - k) * h;
    }
  }
  std::optional<torch::NoGradGuard> guard;
  if (no_grad) guard.emplace();
  std::vector<torch::Tensor> outs;
  for (int64_t t = b.B; t < b.T; ++t) {
    const auto [out, next] = step(b.obs[t], b.ids, h);
    const torch::Tensor k = b.keep(t);
    h = k * next + (1 - k) * h;
    outs.push_back(out);
  }
  return torch::stack(outs);
}

torch::Tensor n_step_targets(const torch::Tensor& r, const torch::Tensor& v, const torch::Tensor& not_term,
                             const torch::Tensor& next_ok, double gamma, int steps) {
  const bool agents = r.dim() == 3;
  const torch::Tensor nt = agents ? not_term.unsqueeze(2) : not_term;
  if (steps <= 1) return r + gamma * nt * v;
  const torch::Tensor ok = agents ? next_ok.unsqueeze(2) : next_ok;
  const int64_t K = r.size(0);
  // x[k + i] for k + i < K, zeros beyond the window.
  auto shift = [K](const torch::Tensor& x, int64_t i) {
    if (i == 0) return x;
    if (i >= K) return torch::zeros_like(x);
    return torch::cat({x.slice(0, i, K), torch::zeros_like(x.slice(0, 0, i))}, 0);
  };
  std::vector<int64_t> shape(static_cast<size_t>(r.dim()), 1);
  shape[0] = K;
  const torch::Tensor k_idx = torch::arange(K, r.options()).view(shape);
  torch::Tensor y = torch::zeros_like(r);
  torch::Tensor run = torch::ones_like(r);  // the chain from k still reaches frame k + i
  double disc = 1.0;
  for (int64_t i = 0; i < steps && i < K; ++i) {
    const torch::Tensor nt_i = shift(nt, i).expand_as(r), ok_i = shift(ok, i).expand_as(r);
    y = y + disc * run * shift(r, i);
    // Go on past k + i when the chain is shorter than steps, k + i was not
    // terminal, the next frame decides and the window holds it.
    const torch::Tensor more = i + 1 == steps ? torch::zeros_like(r)
                                              : run * nt_i * ok_i * (k_idx + (i + 1) < K).to(r.scalar_type());
    y = y + disc * gamma * (run * nt_i - more) * shift(v, i);
    run = more;
    disc *= gamma;
  }
  return y;
}

void side_by_side(const std::function<void()>& a, const std::function<void()>& b) {
  std::exception_ptr failed_a, failed_b;
  std::thread t([&] {
    try {
      a();
    } catch (...) {
      failed_a = std::current_exception();
    }
  });
  try {
    b();
  } catch (...) {
    failed_b = std::current_exception();
  }
  t.join();
  if (failed_a) std::rethrow_exception(failed_a);
  if (failed_b) std::rethrow_exception(failed_b);
}

std::string save_archive(const ArchiveParts& parts, uint64_t updates, uint64_t skipped) {
  torch::serialize::OutputArchive ar;
  ar.write("shape", parts.shape);
  ar.write("algo", torch::tensor(std::vector<int64_t>(parts.algo.begin(), parts.algo.end()), torch::kInt64));
  for (const auto& [key, m] : parts.modules) {
    torch::serialize::OutputArchive a;
    m->save(a);
    ar.write(key, a);
  }
  for (const auto& [key, o] : parts.optimizers) {
    torch::serialize::OutputArchive a;
    o->save(a);
    ar.write(key, a);
  }
  for (const auto& [key, t] : parts.tensors) ar.write(key, t->detach());
  ar.write("updates", torch::tensor(static_cast<int64_t>(updates)));
  ar.write("skipped", torch::tensor(static_cast<int64_t>(skipped)));
  std::ostringstream os;
  ar.save_to(os);
  return os.str();
}

namespace {

std::string ints(const torch::Tensor& t) {
  std::string r;
  const torch::Tensor c = t.to(torch::kCPU);
  for (int64_t k = 0; k < c.numel(); ++k) {
    if (k > 0) r += ',';
    r += std::to_string(c[k].item<int64_t>());
  }
  return r;
}

}  // namespace

void load_archive(const std::string& bytes, const std::string& origin, const ArchiveParts& parts,
                  uint64_t& updates, uint64_t& skipped) {
  try {
    std::istringstream is(bytes);
    torch::serialize::InputArchive ar;
    ar.load_from(is, parts.device);
    std::string algo = "coadm";  // states written before the algorithms had names
    torch::Tensor algo_t;
    if (ar.try_read("algo", algo_t)) {
      const torch::Tensor c = algo_t.to(torch::kCPU);
      algo.clear();
      for (int64_t k = 0; k < c.numel(); ++k) algo += static_cast<char>(c[k].item<int64_t>());
    }
    if (algo != parts.algo) {
      throw UserError(origin + ": learner state of " + algo + ", this run trains " + parts.algo);
    }
    // libtorch's Module::load replaces tensors of any size, so check first.
    torch::Tensor shape;
    ar.read("shape", shape);
    if (!shape.to(torch::kCPU).equal(parts.shape.to(torch::kCPU))) {
      throw UserError(origin + ": learner state has shape " + parts.shape_names + " = (" + ints(shape) +
                      "), this configuration needs (" + ints(parts.shape) + ")");
    }
    for (const auto& [key, m] : parts.modules) {
      torch::serialize::InputArchive a;
      ar.read(key, a);
      m->load(a);
    }
    for (const auto& [key, o] : parts.optimizers) {
      torch::serialize::InputArchive a;
      ar.read(key, a);
      o->load(a);
    }
    for (const auto& [key, t] : parts.tensors) {
      torch::Tensor v;
      ar.read(key, v);
      if (v.numel() != t->numel()) throw UserError(origin + ": " + key + " has another size");
      torch::NoGradGuard g;
      t->copy_(v.view_as(*t));
    }
    torch::Tensor up, sk;
    ar.read("updates", up);
    ar.read("skipped", sk);
    updates = static_cast<uint64_t>(up.item<int64_t>());
    skipped = static_cast<uint64_t>(sk.item<int64_t>());
  } catch (const UserError&) {
    throw;
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    throw UserError(origin + ": learner state does not fit this configuration: " +
                    what.substr(0, what.find('\n')));
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw UserError(origin + ": unreadable learner state: " + what.substr(0, what.find('\n')));
  }
}

double archive_checksum(const ArchiveParts& parts) {
  torch::NoGradGuard g;
  double sum = 0, k = 1;
  for (const auto& [key, m] : parts.modules) {
    for (const auto& p : m->parameters()) {
      sum += k * p.to(torch::kCPU).to(torch::kFloat64).abs().sum().item<double>();
      k += 1;
    }
  }
  for (const auto& [key, t] : parts.tensors) {
    sum += k * t->detach().to(torch::kCPU).to(torch::kFloat64).sum().item<double>();
    k += 1;
  }
  return sum;
}

}  // namespace coadm::rl
