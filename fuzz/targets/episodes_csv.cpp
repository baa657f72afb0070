// An evaluation's episodes.csv (read back when coadm eval resumes or
// reports), and an eval.csv of a training run (read by coadm experiment).
// The first byte picks the reader.
#include "eval/evaluation.hpp"
#include "eval/experiment.hpp"
#include "fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string& file = coadm::fuzz::scratch_file(coadm::fuzz::bytes(data + 1, size - 1), ".csv");
  coadm::fuzz::refused_or_valid([&] {
    if (data[0] % 2 == 0) {
      coadm::eval::read_episodes_csv(file);
    } else {
      coadm::eval::read_run_outcome(file, 0.5);
    }
  });
  return 0;
}
