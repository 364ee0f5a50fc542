#include "core/sealed_archive.h"

#include <array>
#include <cstdio>
#include <cstring>

#include "core/error.h"

namespace metarl {
namespace {

constexpr size_t kEndRecord = 22;  // zip end-of-central-directory record without its comment
constexpr size_t kMaxComment = 0xFFFF;
constexpr const char* kSealPrefix = "metarl-checkpoint ";

uint64_t le(std::string_view b, size_t at, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<size_t>(i)]);
  return v;
}

bool has_signature(std::string_view b, size_t at, uint32_t sig) { return at + 4 <= b.size() && le(b, at, 4) == sig; }

// The end record: the last "PK\5\6" whose comment length reaches exactly the file's end.
bool find_end_record(std::string_view b, size_t* at) {
  if (b.size() < kEndRecord) return false;
  const size_t lowest = b.size() > kEndRecord + kMaxComment ? b.size() - kEndRecord - kMaxComment : 0;
  for (size_t p = b.size() - kEndRecord + 1; p-- > lowest;) {
    if (has_signature(b, p, 0x06054b50) && p + kEndRecord + le(b, p + 20, 2) == b.size()) {
      *at = p;
      return true;
    }
  }
  return false;
}

// The central directory's extent, from the end record or (zip64) its locator and record.
bool central_directory(std::string_view b, size_t end, uint64_t* offset, uint64_t* size, uint64_t* entries,
                       std::string* problem) {
  *entries = le(b, end + 10, 2);
  *size = le(b, end + 12, 4);
  *offset = le(b, end + 16, 4);
  if (*entries != 0xFFFF && *size != 0xFFFFFFFF && *offset != 0xFFFFFFFF) return true;
  if (end < 20 || !has_signature(b, end - 20, 0x07064b50)) return *problem = "zip64 locator missing", false;
  const uint64_t record = le(b, end - 20 + 8, 8);
  if (record > end - 20 || end - 20 - record < 56 || !has_signature(b, static_cast<size_t>(record), 0x06064b50))
    return *problem = "zip64 end record out of place", false;
  *entries = le(b, static_cast<size_t>(record) + 32, 8);
  *size = le(b, static_cast<size_t>(record) + 40, 8);
  *offset = le(b, static_cast<size_t>(record) + 48, 8);
  return true;
}

// A stored entry's bytes against the CRC-32 the zip directory holds for them: zip's own
// per-entry check, which catches a damaged unsealed (format 1) checkpoint before LibTorch's
// reader meets it (fuzzing found that a damaged code entry makes LibTorch abort).
bool entry_data_is_intact(std::string_view b, size_t cd_entry, size_t local, uint64_t cd_offset, uint64_t i,
                          std::string* problem) {
  const uint64_t method = le(b, cd_entry + 10, 2), crc = le(b, cd_entry + 16, 4), size = le(b, cd_entry + 20, 4);
  if (method != 0 || size == 0xFFFFFFFF) return true;  // compressed, or sizes in a zip64 field: not checked here
  const uint64_t data = local + 30 + le(b, local + 26, 2) + le(b, local + 28, 2);
  if (data > cd_offset || size > cd_offset - data)
    return *problem = "zip entry " + std::to_string(i) + "'s data runs past the archive", false;
  if (crc32(b.substr(static_cast<size_t>(data), static_cast<size_t>(size))) != crc)
    return *problem = "zip entry " + std::to_string(i) + " is damaged (its CRC-32 does not match)", false;
  return true;
}

// Walks the central directory: every entry inside it, every local header before it.
bool directory_is_sound(std::string_view b, size_t end, std::string* problem) {
  uint64_t offset = 0, size = 0, entries = 0;
  if (!central_directory(b, end, &offset, &size, &entries, problem)) return false;
  if (offset > end || size > end - offset) return *problem = "its zip directory lies outside the file", false;
  if (entries == 0) return *problem = "its zip directory is empty", false;
  size_t p = static_cast<size_t>(offset);
  const size_t stop = static_cast<size_t>(offset + size);
  for (uint64_t i = 0; i < entries; ++i) {
    if (p + 46 > stop || !has_signature(b, p, 0x02014b50))
      return *problem = "zip directory entry " + std::to_string(i) + " is damaged", false;
    const uint64_t local = le(b, p + 42, 4);
    const size_t entry = 46 + le(b, p + 28, 2) + le(b, p + 30, 2) + le(b, p + 32, 2);
    if (p + entry > stop) return *problem = "zip directory entry " + std::to_string(i) + " overruns it", false;
    if (local != 0xFFFFFFFF && (local + 30 > offset || !has_signature(b, static_cast<size_t>(local), 0x04034b50)))
      return *problem = "zip entry " + std::to_string(i) + " points outside the archive", false;
    if (local != 0xFFFFFFFF && !entry_data_is_intact(b, p, static_cast<size_t>(local), offset, i, problem))
      return false;
    p += entry;
  }
  return true;
}

}  // namespace

uint32_t crc32(std::string_view bytes) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (const char ch : bytes) c = table[(c ^ static_cast<unsigned char>(ch)) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string seal_archive(std::string zip) {
  size_t end = 0;
  if (!find_end_record(zip, &end)) throw Error("internal: the checkpoint archive has no zip end record");
  if (le(zip, end + 20, 2) != 0) throw Error("internal: the checkpoint archive already carries a comment");
  // The comment's length is part of the checksummed bytes, so it is set first; its text has
  // a fixed length (8 hex digits, a 20-digit length field).
  char probe[96];
  const int n = std::snprintf(probe, sizeof probe, "%sformat=%d length=%020zu crc32=%08x", kSealPrefix, kSealedFormat,
                              zip.size(), 0u);
  zip[end + 20] = static_cast<char>(n & 0xFF);
  zip[end + 21] = static_cast<char>((n >> 8) & 0xFF);
  char seal[96];
  std::snprintf(seal, sizeof seal, "%sformat=%d length=%020zu crc32=%08x", kSealPrefix, kSealedFormat, zip.size(),
                crc32(zip));
  zip.append(seal, static_cast<size_t>(n));
  return zip;
}

SealCheck check_sealed_archive(std::string_view b) {
  SealCheck r;
  size_t end = 0;
  if (!find_end_record(b, &end)) {
    r.problem = b.size() < kEndRecord ? "too short to be a checkpoint (" + std::to_string(b.size()) + " bytes)"
                                      : "no zip end record: truncated, or not a checkpoint";
    return r;
  }
  const std::string_view comment = b.substr(end + kEndRecord);
  if (comment.empty()) {
    r.format = 1;
    r.ok = directory_is_sound(b, end, &r.problem);
    return r;
  }
  int format = 0;
  size_t length = 0;
  unsigned crc = 0;
  char tail = 0;
  const std::string text(comment);
  if (text.rfind(kSealPrefix, 0) != 0 ||
      std::sscanf(text.c_str() + std::strlen(kSealPrefix), "format=%d length=%zu crc32=%8x%c", &format, &length, &crc,
                  &tail) != 3) {
    r.problem = "its zip comment is not a metarl seal";
    return r;
  }
  r.format = format;
  if (format != kSealedFormat) {
    r.problem = "format " + std::to_string(format) + " (this metarl reads formats 1 and " +
                std::to_string(kSealedFormat) + "; written by a newer metarl?)";
    return r;
  }
  if (length != end + kEndRecord) {
    r.problem = "its seal gives " + std::to_string(length) + " archive bytes, the file holds " +
                std::to_string(end + kEndRecord) + " (truncated or spliced)";
    return r;
  }
  if (crc32(b.substr(0, length)) != crc) {
    r.problem = "checksum mismatch (the file was damaged after it was written)";
    return r;
  }
  r.ok = directory_is_sound(b, end, &r.problem);
  return r;
}

}  // namespace metarl
