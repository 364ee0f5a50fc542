#pragma once
// Our own integrity check around a checkpoint, made before LibTorch parses a byte of it
// (LibTorch's archive reader trusts its input). A checkpoint is a zip archive (what
// torch::serialize writes, and what torch.jit.load opens); the seal goes where zip keeps
// archive-level text, the end record's comment:
//   "metarl-checkpoint <format> length=<bytes before the comment> crc32=<8 hex digits>"
// with the CRC-32 taken over every byte before the comment. Zip readers ignore the comment,
// so a sealed checkpoint is still an ordinary archive. Checkpoints written before the seal
// (format 1) have no comment: they get a structural check of the zip directory instead.
#include <cstdint>
#include <string>
#include <string_view>

namespace metarl {

constexpr int kSealedFormat = 2;

// Appends the seal to a zip archive's bytes; throws Error when `zip` has no end record or
// already carries a comment.
std::string seal_archive(std::string zip);

struct SealCheck {
  bool ok = false;
  int format = 0;       // 2: sealed; 1: an unsealed zip that passed the structural check
  std::string problem;  // why not ok, in words fit for an error message
};
// Checks `bytes` without trusting any of it: every offset and length is bounds-checked.
SealCheck check_sealed_archive(std::string_view bytes);

uint32_t crc32(std::string_view bytes);

}  // namespace metarl
