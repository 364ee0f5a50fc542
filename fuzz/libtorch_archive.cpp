// What LibTorch's archive reader does with a damaged checkpoint that passes our own check
// (an unsealed, format-1 zip whose directory is sound: mutated sealed files fail the CRC).
// LibTorch is not built for fuzzing and its maintainers treat checkpoints as trusted input:
// this target only lists what it finds (docs/results/fuzzing.md), nothing here is fixed. A c10::Error
// is LibTorch's own clean refusal; a crash or another exception is a finding.
#include <torch/torch.h>

#include "core/sealed_archive.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = metarl::fuzz::text_of(data, size);
  if (!metarl::check_sealed_archive(bytes).ok) return 0;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    torch::Tensor t;
    if (archive.try_read("update", t)) (void)t.numel();
    torch::serialize::InputArchive model;
    (void)archive.try_read("model", model);
  } catch (const c10::Error&) {
    // refused cleanly
  }
  return 0;
}
