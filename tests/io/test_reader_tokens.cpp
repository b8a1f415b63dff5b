// The readers' shared pieces on their own: the text cursor (words, comments,
// line numbers, numbers, messages) and the binary decoder (byte orders,
// run-time types, saturation, bounds).
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "io/binary_decoder.hpp"
#include "io/text_cursor.hpp"
#include "tetcast/error.hpp"

namespace tetcast::io {
namespace {

// The message of what `f` throws, or "" if it does not throw.
template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TextCursor, WordsLinesAndComments) {
  TextCursor in("a, b # c d\n\n  e\tf,g\n", TextSyntax{" \t\r\n,", "#"}, "f.txt");
  EXPECT_EQ(in.word(), "a");
  EXPECT_EQ(in.word_on_line(), "b");
  EXPECT_FALSE(in.more_on_line());  // the comment ends the line's words
  EXPECT_EQ(in.word_on_line(), "");
  EXPECT_EQ(in.word(), "e");
  EXPECT_EQ(in.line_at(in.offset()), 3u);
  EXPECT_EQ(in.word(), "f");
  EXPECT_EQ(in.word(), "g");
  EXPECT_TRUE(in.at_end());
  EXPECT_EQ(in.word(), "");
}

TEST(TextCursor, RestOfLineTrimsAndConsumesTheNewline) {
  TextCursor in("first line \r\nsecond\nlast");
  EXPECT_EQ(in.rest_of_line(), "first line");
  EXPECT_EQ(in.word(), "second");
  EXPECT_EQ(in.rest_of_line(), "");
  EXPECT_EQ(in.rest_of_line(), "last");
  EXPECT_EQ(in.remaining(), 0u);
}

TEST(TextCursor, WhereMessagesPoint) {
  TextCursor in("1 2\n3 x\n", {}, "m.msh");
  in.set_context("$Nodes");
  EXPECT_EQ(in.next_integer("a"), 1);
  EXPECT_EQ(in.next_integer("a"), 2);
  EXPECT_EQ(in.next_integer("a"), 3);
  EXPECT_EQ(message_of([&] { in.next_integer("a node tag"); }),
            "m.msh: $Nodes, line 2: expected a node tag (an integer), found \"x\"");
  EXPECT_EQ(message_of([&] { in.next_real("a coordinate"); }),
            "m.msh: $Nodes, line 3: file ends, expected a coordinate (truncated)");
  in.set_binary(true);
  in.set_context({});
  EXPECT_EQ(in.where_at(5), "m.msh: byte 5: ");
}

TEST(TextCursor, NumbersAreWholeTokens) {
  int64_t i = 0;
  double d = 0;
  EXPECT_EQ(parse_number("42", i), std::errc());
  EXPECT_EQ(i, 42);
  EXPECT_EQ(parse_number("42x", i), std::errc::invalid_argument);
  EXPECT_EQ(parse_number("", i), std::errc::invalid_argument);
  EXPECT_EQ(parse_number("99999999999999999999", i), std::errc::result_out_of_range);
  EXPECT_EQ(parse_number("-1.5e3", d), std::errc());
  EXPECT_EQ(d, -1500.0);
  EXPECT_EQ(parse_number("1e999x", d), std::errc::invalid_argument);
  TextCursor in("1e-400 1e400");
  EXPECT_EQ(in.next_real("a"), 0.0);  // beyond double's range: as strtod reads it
  EXPECT_TRUE(std::isinf(in.next_real("a")));
}

TEST(TextCursor, CountsMustFitTheBytesLeft) {
  TextCursor in("3\n1 2 3\n", {}, "c.txt");
  in.word();
  EXPECT_EQ(in.checked_count(3, 2, "the count"), 3u);
  EXPECT_NE(message_of([&] { in.checked_count(5, 2, "the count"); })
                .find("the count is 5 but only 7 bytes are left, room for at most 3"),
            std::string::npos);
  EXPECT_NE(message_of([&] { in.checked_count(-1, 2, "the count"); }).find("the count is negative (-1)"),
            std::string::npos);
}

TEST(TextCursor, MessagesShowTextPrintably) {
  EXPECT_EQ(quoted(std::string_view("a\0b", 3)), "\"a?b\"");
  EXPECT_EQ(printable(std::string(50, 'x')), std::string(40, 'x') + "...");
}

TEST(BinaryDecoder, ByteOrdersAndTypes) {
  const unsigned char bytes[] = {0x00, 0x00, 0x00, 0x01, 0x3f, 0x80, 0x00, 0x00, 0xff, 0xfe};
  const std::string_view data(reinterpret_cast<const char*>(bytes), sizeof bytes);
  const BinaryDecoder big(data, ByteOrder::big), little(data, ByteOrder::little);
  EXPECT_EQ(big.at<int32_t>(0), 1);
  EXPECT_EQ(little.at<int32_t>(0), 1 << 24);
  EXPECT_EQ(big.at<float>(4), 1.0f);
  EXPECT_EQ(big.value_at<int64_t>(8, NumberType::i16), -2);
  EXPECT_EQ(big.value_at<int64_t>(8, NumberType::u16), 0xfffe);
  EXPECT_EQ(big.value_at<double>(8, NumberType::i8), -1.0);
}

TEST(BinaryDecoder, RunsOfValues) {
  std::vector<unsigned char> bytes;
  for (uint16_t v : {1, 2, 300}) {
    bytes.push_back(uint8_t(v >> 8));
    bytes.push_back(uint8_t(v));
  }
  const BinaryDecoder big({reinterpret_cast<const char*>(bytes.data()), bytes.size()}, ByteOrder::big);
  std::vector<double> out(3);
  big.each<double>(0, 3, NumberType::u16, [&](size_t i, double v) { out[i] = v; });
  EXPECT_EQ(out, (std::vector<double>{1, 2, 300}));
}

TEST(BinaryDecoder, UnsignedBeyondSignedSaturates) {
  const std::string bytes(8, '\xff');
  const BinaryDecoder d(bytes, ByteOrder::little);
  EXPECT_EQ(d.value_at<int64_t>(0, NumberType::u64), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(d.value_at<int64_t>(0, NumberType::i64), -1);
}

TEST(BinaryDecoder, BoundsAreChecked) {
  const std::string bytes(6, '\0');
  const BinaryDecoder d(bytes, ByteOrder::little, "b.bin");
  EXPECT_TRUE(d.fits(2, 1, 4));
  EXPECT_FALSE(d.fits(4, 1, 4));
  EXPECT_FALSE(d.fits(7, 0, 1));
  EXPECT_EQ(message_of([&] { d.at<uint32_t>(4); }),
            "b.bin: byte 4: a 4-byte value would run past the end of the 6 bytes there are (truncated)");
  EXPECT_NE(message_of([&] { d.each<double>(0, 2, NumberType::f32, [](size_t, double) {}); }).find("2 values of 4 bytes"),
            std::string::npos);
}

TEST(BinaryDecoder, SwapsInPlace) {
  uint32_t v[2] = {0x01020304u, 0x0a0b0c0du};
  byte_swap_each(v, 2, 4);
  EXPECT_EQ(v[0], 0x04030201u);
  EXPECT_EQ(v[1], 0x0d0c0b0au);
  EXPECT_EQ(byte_swap(uint16_t(0x1234)), 0x3412);
}

}  // namespace
}  // namespace tetcast::io
