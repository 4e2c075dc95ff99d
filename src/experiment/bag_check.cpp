// Structural check of rosbag v2.0 files (see bag_check.hpp). Layout (wiki.ros.org/Bags/Format/2.0):
//   "#ROSBAG V2.0\n", then records: header_len u32, header (fields: len u32, "name=value"),
//   data_len u32, data. The bag header (op 3) comes first; chunks (op 5, holding connection
//   op 7 and message op 2 records) each followed by index records (op 4); at index_pos the
//   connection records (op 7) and chunk info records (op 6). Integers are little-endian.
#include "vibrobed/experiment/bag_check.hpp"

#include <fmt/core.h>

#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace vibrobed::experiment {

namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::uint64_t kMagicLen = 13;
enum Op : std::uint8_t {
  kMessage = 2,
  kBagHeader = 3,
  kIndex = 4,
  kChunk = 5,
  kChunkInfo = 6,
  kConnection = 7
};

struct Bad {
  std::string reason;
};

std::uint64_t le(const std::string& b, std::uint64_t pos, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[pos + i]);
  return v;
}

struct Record {
  std::uint64_t pos = 0;  // of header_len
  std::uint8_t op = 0;
  std::map<std::string, std::string> fields;
  std::uint64_t data_pos = 0;
  std::uint64_t data_len = 0;
  std::uint64_t end = 0;

  std::uint64_t uint(const char* name, int bytes) const {
    const auto it = fields.find(name);
    if (it == fields.end())
      throw Bad{fmt::format("record at byte {} (op {}): no '{}' field", pos, int(op), name)};
    if (it->second.size() != static_cast<std::size_t>(bytes))
      throw Bad{fmt::format("record at byte {} (op {}): field '{}' has {} bytes, expected {}", pos,
                            int(op), name, it->second.size(), bytes)};
    return le(it->second, 0, bytes);
  }
};

// Header fields of [begin, end): each "len u32, name=value" inside the range.
std::map<std::string, std::string> parse_fields(const std::string& b, std::uint64_t begin,
                                                std::uint64_t end, std::uint64_t record_pos) {
  std::map<std::string, std::string> f;
  std::uint64_t p = begin;
  while (p < end) {
    if (end - p < 4)
      throw Bad{fmt::format("record at byte {}: truncated header field length", record_pos)};
    const std::uint64_t len = le(b, p, 4);
    p += 4;
    if (len > end - p)
      throw Bad{fmt::format("record at byte {}: header field of {} bytes exceeds its header",
                            record_pos, len)};
    const std::string field = b.substr(p, len);
    const std::size_t eq = field.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Bad{fmt::format("record at byte {}: header field without 'name='", record_pos)};
    f[field.substr(0, eq)] = field.substr(eq + 1);
    p += len;
  }
  return f;
}

// The record at pos, which must lie inside [pos, limit).
Record parse_record(const std::string& b, std::uint64_t pos, std::uint64_t limit) {
  Record r;
  r.pos = pos;
  if (limit - pos < 4) throw Bad{fmt::format("record at byte {}: truncated header length", pos)};
  const std::uint64_t hlen = le(b, pos, 4);
  if (hlen > limit - pos - 4)
    throw Bad{fmt::format("record at byte {}: header length {} exceeds its container ({} bytes)",
                          pos, hlen, limit - pos - 4)};
  r.fields = parse_fields(b, pos + 4, pos + 4 + hlen, pos);
  const auto op = r.fields.find("op");
  if (op == r.fields.end() || op->second.size() != 1)
    throw Bad{fmt::format("record at byte {}: no one-byte 'op' field", pos)};
  r.op = static_cast<std::uint8_t>(op->second[0]);
  if (r.op < kMessage || r.op > kConnection)
    throw Bad{fmt::format("record at byte {}: unknown op {}", pos, int(r.op))};
  const std::uint64_t dl_pos = pos + 4 + hlen;
  if (limit - dl_pos < 4) throw Bad{fmt::format("record at byte {}: truncated data length", pos)};
  r.data_len = le(b, dl_pos, 4);
  r.data_pos = dl_pos + 4;
  if (r.data_len > limit - r.data_pos)
    throw Bad{fmt::format("record at byte {}: data length {} exceeds its container ({} bytes)", pos,
                          r.data_len, limit - r.data_pos)};
  r.end = r.data_pos + r.data_len;
  return r;
}

struct Chunk {
  std::map<std::uint64_t, std::uint32_t> messages;      // offset in the chunk's data -> conn
  std::map<std::uint32_t, std::uint64_t> index_counts;  // conn -> entries of its index record
  int index_records = 0;
  std::set<std::uint32_t> conns;  // of the messages
};

void check(const std::string& b) {
  if (b.size() < kMagicLen || b.compare(0, kMagicLen, kMagic) != 0)
    throw Bad{"not a rosbag v2.0 file (no '#ROSBAG V2.0' magic)"};
  const std::uint64_t size = b.size();
  const Record head = parse_record(b, kMagicLen, size);
  if (head.op != kBagHeader) throw Bad{"the first record is not the bag header"};
  const std::uint64_t index_pos = head.uint("index_pos", 8);
  const std::uint64_t conn_count = head.uint("conn_count", 4);
  const std::uint64_t chunk_count = head.uint("chunk_count", 4);
  if (index_pos == 0) throw Bad{"bag header: index_pos 0 (unindexed bag; try rosbag reindex)"};
  if (index_pos < head.end || index_pos >= size)
    throw Bad{fmt::format("bag header: index_pos {} outside the records ({}..{})", index_pos,
                          head.end, size)};

  std::map<std::uint64_t, Chunk> chunks;  // by position of the chunk record
  Chunk* last = nullptr;
  std::uint64_t p = head.end;
  while (p < index_pos) {
    const Record r = parse_record(b, p, index_pos);
    if (r.op == kChunk) {
      const auto comp = r.fields.find("compression");
      if (comp == r.fields.end()) throw Bad{fmt::format("chunk at byte {}: no compression", p)};
      if (comp->second != "none")
        throw Bad{
            fmt::format("chunk at byte {}: compression '{}' is not checked (only 'none'; "
                        "rosbag decompress makes one)",
                        p, comp->second)};
      if (r.uint("size", 4) != r.data_len)
        throw Bad{fmt::format("chunk at byte {}: size {} != data length {}", p, r.uint("size", 4),
                              r.data_len)};
      Chunk& c = chunks[p];
      std::uint64_t q = r.data_pos;
      while (q < r.end) {
        const Record in = parse_record(b, q, r.end);
        if (in.op == kMessage) {
          const auto conn = static_cast<std::uint32_t>(in.uint("conn", 4));
          in.uint("time", 8);
          c.messages[q - r.data_pos] = conn;
          c.conns.insert(conn);
        } else if (in.op == kConnection) {
          in.uint("conn", 4);
          if (!in.fields.count("topic"))
            throw Bad{fmt::format("connection at byte {}: no topic", q)};
        } else {
          throw Bad{fmt::format("record at byte {} inside a chunk has op {}", q, int(in.op))};
        }
        q = in.end;
      }
      last = &c;
    } else if (r.op == kIndex) {
      if (last == nullptr) throw Bad{fmt::format("index record at byte {} before any chunk", p)};
      if (r.uint("ver", 4) != 1) throw Bad{fmt::format("index record at byte {}: ver != 1", p)};
      const auto conn = static_cast<std::uint32_t>(r.uint("conn", 4));
      const std::uint64_t count = r.uint("count", 4);
      if (r.data_len != count * 12)
        throw Bad{fmt::format("index record at byte {}: {} entries need {} bytes, has {}", p, count,
                              count * 12, r.data_len)};
      for (std::uint64_t i = 0; i < count; ++i) {
        const std::uint64_t off = le(b, r.data_pos + 12 * i + 8, 4);
        const auto m = last->messages.find(off);
        if (m == last->messages.end() || m->second != conn)
          throw Bad{
              fmt::format("index record at byte {}: entry {} points at offset {}, not a "
                          "message of connection {}",
                          p, i, off, conn)};
      }
      last->index_counts[conn] += count;
      ++last->index_records;
    } else {
      throw Bad{fmt::format("record at byte {}: op {} before index_pos", p, int(r.op))};
    }
    p = r.end;
  }
  if (p != index_pos)
    throw Bad{fmt::format("records end at byte {}, not at index_pos {}", p, index_pos)};

  std::set<std::uint32_t> conns;
  std::uint64_t n_chunk_infos = 0;
  std::set<std::uint64_t> chunks_seen;
  while (p < size) {
    const Record r = parse_record(b, p, size);
    if (r.op == kConnection) {
      if (n_chunk_infos > 0) throw Bad{fmt::format("connection at byte {} after chunk infos", p)};
      conns.insert(static_cast<std::uint32_t>(r.uint("conn", 4)));
      if (!r.fields.count("topic")) throw Bad{fmt::format("connection at byte {}: no topic", p)};
      const auto h = parse_fields(b, r.data_pos, r.end, p);
      if (!h.count("type") || !h.count("md5sum"))
        throw Bad{fmt::format("connection at byte {}: no type or md5sum", p)};
    } else if (r.op == kChunkInfo) {
      ++n_chunk_infos;
      if (r.uint("ver", 4) != 1) throw Bad{fmt::format("chunk info at byte {}: ver != 1", p)};
      const std::uint64_t pos = r.uint("chunk_pos", 8);
      r.uint("start_time", 8);
      r.uint("end_time", 8);
      const std::uint64_t count = r.uint("count", 4);
      if (r.data_len != count * 8)
        throw Bad{fmt::format("chunk info at byte {}: {} entries need {} bytes, has {}", p, count,
                              count * 8, r.data_len)};
      const auto c = chunks.find(pos);
      if (c == chunks.end() || !chunks_seen.insert(pos).second)
        throw Bad{
            fmt::format("chunk info at byte {}: chunk_pos {} is not a chunk (or twice)", p, pos)};
      if (static_cast<std::uint64_t>(c->second.index_records) != count)
        throw Bad{fmt::format("chunk at byte {}: {} index records, its chunk info says {}", pos,
                              c->second.index_records, count)};
      for (std::uint64_t i = 0; i < count; ++i) {
        const auto conn = static_cast<std::uint32_t>(le(b, r.data_pos + 8 * i, 4));
        const std::uint64_t n = le(b, r.data_pos + 8 * i + 4, 4);
        const auto ic = c->second.index_counts.find(conn);
        if (ic == c->second.index_counts.end() || ic->second != n)
          throw Bad{
              fmt::format("chunk info at byte {}: connection {} count {} differs from the "
                          "chunk's index",
                          p, conn, n)};
      }
    } else {
      throw Bad{fmt::format("record at byte {}: op {} after index_pos", p, int(r.op))};
    }
    p = r.end;
  }
  if (conns.size() != conn_count)
    throw Bad{fmt::format("bag header: conn_count {}, the index has {} connections", conn_count,
                          conns.size())};
  if (n_chunk_infos != chunk_count || chunks.size() != chunk_count)
    throw Bad{fmt::format("bag header: chunk_count {}, the file has {} chunks and {} chunk infos",
                          chunk_count, chunks.size(), n_chunk_infos)};
  for (const auto& [pos, c] : chunks)
    for (const std::uint32_t conn : c.conns)
      if (!conns.count(conn))
        throw Bad{fmt::format("chunk at byte {}: message of undeclared connection {}", pos, conn)};
}

}  // namespace

BagCheck check_bag_bytes(const std::string& bytes) {
  BagCheck out;
  try {
    check(bytes);
    out.ok = true;
  } catch (const Bad& bad) {
    out.reason = bad.reason;
  }
  return out;
}

BagCheck check_bag_structure(const std::filesystem::path& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) return {false, "cannot open for reading"};
  std::ostringstream ss;
  ss << is.rdbuf();
  if (is.bad()) return {false, "read error"};
  return check_bag_bytes(ss.str());
}

}  // namespace vibrobed::experiment
