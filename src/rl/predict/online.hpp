// The learner's prediction network, trained online (DESIGN.md section 5),
// behind a torch-free header so the training job compiles without libtorch
// (the implementation lives with the libtorch twin, rl/nets/predictor_net.cpp).
//
// A FIFO ring of the newest `capacity` windows, filled with whole UAV
// flights of graph frames as the edges send them (PredictionSamples); one
// Adam step on the masked MSE per update() on `batch` windows drawn
// uniformly; its own optimizer (the actor-critic's are not touched).
// save/load carry the network and its optimizer (a checkpoint section).
#pragma once

#include <cstdint>
#include <istream>
#include <memory>
#include <ostream>
#include <span>

#include "core/rng.hpp"
#include "rl/predict/graph.hpp"
#include "rl/predict/predictor_model.hpp"

namespace coadm::rl::predict {

struct PredictorStep {
  double loss = 0;                    // masked MSE of the batch before the step (NaN: no step)
  double constant_velocity_loss = 0;  // the constant-velocity reference on the same batch
};

class OnlinePredictor {
 public:
  OnlinePredictor(const PredictorShape& shape, const GraphScale& scale, double learning_rate,
                  size_t capacity, uint64_t seed);
  ~OnlinePredictor();
  OnlinePredictor(const OnlinePredictor&) = delete;
  OnlinePredictor& operator=(const OnlinePredictor&) = delete;

  const PredictorShape& shape() const;
  const GraphScale& scale() const;
  // A UAV's flight or a piece of it: windows from frames[first] on.
  void add_episode(std::span<const GraphFrame> frames, int first = 0);
  const PredictionSamples& samples() const;
  // One step; NaN losses (no step) while the buffer holds fewer than `batch`.
  PredictorStep update(int batch, Rng& rng);
  uint64_t steps() const;
  // The network as the torch-free model (actor file, edges).
  PredictorModel model() const;
  void save(std::ostream& out) const;
  void load(std::istream& in);  // throws UserError on a foreign or damaged stream

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadm::rl::predict
