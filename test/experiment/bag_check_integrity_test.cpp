// The rosbag v2.0 structural check on a bag built here byte by byte from the format
// specification (one chunk with a connection and a message, its index, the connection and
// chunk info records at index_pos): the whole bag passes; every truncation, a broken length,
// an unindexed or compressed bag, an index pointing off a message and swapped records are
// refused with a reason; every single-bit flip returns (never throws or crashes).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "vibrobed/experiment/bag_check.hpp"

namespace vibrobed::experiment {
namespace {

std::string u32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  return s;
}
std::string u64(std::uint64_t v) {
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  return s;
}
std::string field(const std::string& name, const std::string& value) {
  return u32(static_cast<std::uint32_t>(name.size() + 1 + value.size())) + name + "=" + value;
}
std::string op(int code) {
  return field("op", std::string(1, static_cast<char>(code)));
}
std::string record(const std::string& header, const std::string& data) {
  return u32(static_cast<std::uint32_t>(header.size())) + header +
         u32(static_cast<std::uint32_t>(data.size())) + data;
}

struct Parts {
  std::string head, chunk, index, conn, chunk_info;
  std::string bag() const { return "#ROSBAG V2.0\n" + head + chunk + index + conn + chunk_info; }
};

Parts make_parts(const std::string& compression = "none", bool zero_index_pos = false) {
  const std::string conn_header = field("topic", "/t") + field("type", "std_msgs/Empty") +
                                  field("md5sum", "d41d8cd98f00b204e9800998ecf8427e");
  const std::string conn_in_chunk =
      record(op(7) + field("conn", u32(0)) + field("topic", "/t"), conn_header);
  const std::string msg = record(op(2) + field("conn", u32(0)) + field("time", u64(5)), "abc");
  const std::string inner = conn_in_chunk + msg;
  Parts p;
  const std::string head_fields_probe = op(3) + field("index_pos", u64(0)) +
                                        field("conn_count", u32(1)) + field("chunk_count", u32(1));
  const std::string padding(64, ' ');
  const std::uint64_t head_len = record(head_fields_probe, padding).size();
  const std::uint64_t chunk_pos = 13 + head_len;
  p.chunk = record(op(5) + field("compression", compression) +
                       field("size", u32(static_cast<std::uint32_t>(inner.size()))),
                   inner);
  p.index = record(op(4) + field("ver", u32(1)) + field("conn", u32(0)) + field("count", u32(1)),
                   u64(5) + u32(static_cast<std::uint32_t>(conn_in_chunk.size())));
  const std::uint64_t index_pos = chunk_pos + p.chunk.size() + p.index.size();
  p.head = record(op(3) + field("index_pos", u64(zero_index_pos ? 0 : index_pos)) +
                      field("conn_count", u32(1)) + field("chunk_count", u32(1)),
                  padding);
  p.conn = record(op(7) + field("conn", u32(0)) + field("topic", "/t"), conn_header);
  p.chunk_info =
      record(op(6) + field("ver", u32(1)) + field("chunk_pos", u64(chunk_pos)) +
                 field("start_time", u64(5)) + field("end_time", u64(5)) + field("count", u32(1)),
             u32(0) + u32(1));
  return p;
}

TEST(BagCheckIntegrity, WellFormedBagPasses) {
  const BagCheck c = check_bag_bytes(make_parts().bag());
  EXPECT_TRUE(c.ok) << c.reason;
}

TEST(BagCheckIntegrity, EveryTruncationIsRefused) {
  const std::string bag = make_parts().bag();
  for (std::size_t n = 0; n < bag.size(); ++n) {
    const BagCheck c = check_bag_bytes(bag.substr(0, n));
    EXPECT_FALSE(c.ok) << "prefix of " << n << " bytes passed";
    EXPECT_FALSE(c.reason.empty());
  }
}

TEST(BagCheckIntegrity, NamesWhatIsWrong) {
  EXPECT_NE(check_bag_bytes("#ROSBAG V1.2\n").reason.find("magic"), std::string::npos);
  EXPECT_NE(check_bag_bytes(make_parts("none", true).bag()).reason.find("unindexed"),
            std::string::npos);
  EXPECT_NE(check_bag_bytes(make_parts("bz2").bag()).reason.find("compression 'bz2'"),
            std::string::npos);
  // A header length of 2^32-1 in the chunk record.
  Parts p = make_parts();
  p.chunk.replace(0, 4, u32(0xffffffffu));
  EXPECT_NE(check_bag_bytes(p.bag()).reason.find("header length 4294967295 exceeds"),
            std::string::npos)
      << check_bag_bytes(p.bag()).reason;
  // The index entry pointing at the connection record (offset 0), not at the message.
  p = make_parts();
  p.index.replace(p.index.size() - 4, 4, u32(0));
  EXPECT_NE(check_bag_bytes(p.bag()).reason.find("not a message of connection 0"),
            std::string::npos)
      << check_bag_bytes(p.bag()).reason;
  // Connection and chunk info records swapped.
  p = make_parts();
  std::swap(p.conn, p.chunk_info);
  EXPECT_FALSE(check_bag_bytes(p.bag()).ok);
  // The bag header counting two connections.
  p = make_parts();
  const std::size_t at = p.head.find("conn_count=") + 11;
  p.head.replace(at, 4, u32(2));
  EXPECT_NE(check_bag_bytes(p.bag()).reason.find("conn_count 2"), std::string::npos)
      << check_bag_bytes(p.bag()).reason;
}

TEST(BagCheckIntegrity, EverySingleBitFlipReturnsAndMostAreRefused) {
  const std::string bag = make_parts().bag();
  int refused = 0, total = 0;
  for (std::size_t i = 0; i < bag.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      std::string m = bag;
      m[i] = static_cast<char>(m[i] ^ (1 << bit));
      const BagCheck c = check_bag_bytes(m);  // must not throw or crash
      refused += c.ok ? 0 : 1;
      ++total;
    }
  // Flips in padding, payload, times, the md5sum or the topic text keep the structure; all
  // flips in lengths, ops and offsets must be caught. Those are well over half the bytes here.
  EXPECT_GT(refused, total / 2) << refused << " of " << total;
  EXPECT_LT(refused, total) << "flips in the padding cannot matter";
}

}  // namespace
}  // namespace vibrobed::experiment
