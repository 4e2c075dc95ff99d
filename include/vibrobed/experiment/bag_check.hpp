// A structural check of a rosbag v2.0 file, written from the format specification
// (wiki.ros.org/Bags/Format/2.0) with std only, so that rosbag's own parser is never handed a
// file whose record lengths, header fields or index do not hold together (rosbag trusts them
// and dies with SIGSEGV on some damaged files). It reads the whole file; it does not
// deserialize messages (roscpp's deserializer bounds-checks those itself).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace vibrobed::experiment {

/// What a structural check found: ok, or the first problem in one line ("record at byte 4117:
/// header length 4294967295 exceeds the file (8192 bytes)").
struct BagCheck {
  bool ok = false;
  std::string reason;
};

/// Checks magic, every record's lengths and header fields, the bag header's index_pos,
/// conn_count and chunk_count, each uncompressed chunk's inner records, the index records after
/// each chunk (count and offsets pointing at message records of their connection) and the chunk
/// info records (chunk_pos at a chunk, per-connection counts). Compressed chunks are refused
/// (their inner records cannot be checked without decompressing). Never throws for bad bytes.
BagCheck check_bag_structure(const std::filesystem::path& path);
/// The same for bytes in memory (the fuzz test's mutants).
BagCheck check_bag_bytes(const std::string& bytes);

}  // namespace vibrobed::experiment
