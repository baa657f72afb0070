#include "edgecloud/transport.hpp"

namespace coadm::edgecloud {

using namespace coadm::rl;  // the learners, pools, items and configs the roles compose

bool InProcessTransport::push(ExperienceChunk&& chunk) {
  std::unique_lock lock(mu_);
  not_full_.wait(lock, [&] { return closed_ || queue_.size() < capacity_; });
  if (closed_) return false;
  queue_.push_back(std::move(chunk));
  not_empty_.notify_one();
  return true;
}

std::optional<ExperienceChunk> InProcessTransport::pop(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  not_empty_.wait_for(lock, timeout, [&] { return closed_ || !queue_.empty(); });
  if (queue_.empty()) return std::nullopt;
  ExperienceChunk c = std::move(queue_.front());
  queue_.pop_front();
  not_full_.notify_one();
  return c;
}

std::optional<PolicySnapshot> InProcessTransport::latest(uint64_t have) {
  std::lock_guard lock(mu_);
  if (!policy_ || policy_->version <= have) return std::nullopt;
  return policy_;
}

std::optional<PolicySnapshot> InProcessTransport::wait_first() {
  std::unique_lock lock(mu_);
  has_policy_.wait(lock, [&] { return closed_ || policy_.has_value(); });
  return policy_;
}

void InProcessTransport::publish(PolicySnapshot snapshot) {
  std::lock_guard lock(mu_);
  policy_ = std::move(snapshot);
  has_policy_.notify_all();
}

void InProcessTransport::close() {
  std::lock_guard lock(mu_);
  closed_ = true;
  not_full_.notify_all();
  not_empty_.notify_all();
  has_policy_.notify_all();
}

size_t InProcessTransport::queued() const {
  std::lock_guard lock(mu_);
  return queue_.size();
}

}  // namespace coadm::edgecloud
