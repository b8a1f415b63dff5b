#pragma once
// Words of the text formats (legacy VTK, Gmsh, TetGen, the ascii arrays of
// VTK XML), read in place: a word is a view into the file's bytes and a
// number is parsed with std::from_chars, so reading allocates nothing per
// word. Which characters separate words, and which start comments, is the
// format's. Line numbers are counted only for a message: the hot loops
// never look at them.
#include <array>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

namespace tetcast::io {

// The whole of `token` as a number: errc() if it is one, result_out_of_range
// if it is a number beyond T's range, invalid_argument for anything else
// (an empty token, trailing characters).
template <class T>
std::errc parse_number(std::string_view token, T& out) {
  const char* end = token.data() + token.size();
  const auto [stop, ec] = std::from_chars(token.data(), end, out);
  if (stop != end) return std::errc::invalid_argument;
  return ec;
}

// What strtod makes of a number that from_chars finds out of range: 0 or a
// subnormal below double's range, an infinity above.
double nearest_double(std::string_view token);

// Text from a file for a message: at most 40 characters, the unprintable
// ones as '?', and "..." if it was longer; quoted() adds the quotes.
std::string printable(std::string_view text);
std::string quoted(std::string_view text);

// How a format separates its words.
struct TextSyntax {
  std::string_view spaces = " \t\r\n";  // separate words; '\n' always ends a line
  std::string_view comments = {};        // each starts a comment that runs to the line's end
};

class TextCursor {
 public:
  // `name` (the file's path) starts the messages of fail().
  explicit TextCursor(std::string_view text, const TextSyntax& syntax = {}, std::string name = {});

  // --- the position
  std::string_view text() const { return text_; }
  size_t offset() const { return pos_; }
  size_t remaining() const { return text_.size() - pos_; }
  const char* here() const { return text_.data() + pos_; }
  void advance(size_t bytes) { pos_ += bytes; }  // the caller checked there are as many
  void seek(size_t offset) { pos_ = offset; }

  // --- words
  bool is_space(char c) const { return kind(c) == Kind::space || kind(c) == Kind::newline; }

  // Past spaces, line ends and comments.
  void skip_space() { skip(false); }
  // Past spaces and comments, up to the end of the line.
  void skip_space_on_line() { skip(true); }

  bool at_end() {
    skip_space();
    return pos_ == text_.size();
  }
  // Whether the current line has another word.
  bool more_on_line() {
    skip_space_on_line();
    return pos_ < text_.size() && kind(text_[pos_]) == Kind::word;
  }

  // The next word, across lines; empty at the end.
  std::string_view word() {
    skip_space();
    return take_word();
  }
  // The next word on the current line; empty if the line has no more.
  std::string_view word_on_line() {
    skip_space_on_line();
    return take_word();
  }
  // The rest of the current line without its trailing spaces; its '\n' is
  // consumed.
  std::string_view rest_of_line();

  // --- messages: "NAME: [CONTEXT, ]line N: what", or "byte N" in binary parts
  void set_binary(bool binary) { binary_ = binary; }
  bool binary() const { return binary_; }
  void set_context(std::string context) { context_ = std::move(context); }
  size_t line_at(size_t offset) const;
  std::string where_at(size_t offset) const;
  [[noreturn]] void fail(const std::string& what) const { fail_at(pos_, what); }
  [[noreturn]] void fail_at(size_t offset, const std::string& what) const;

  // --- reads that name what they expect, for the messages when it is not there
  // "file ends, expected WHAT (truncated)" at the end.
  std::string_view expect_word(const char* what) {
    const std::string_view w = word();
    if (w.empty()) fail_missing(what);
    return w;
  }
  // "the line ends, expected WHAT" at the end of the line.
  std::string_view expect_word_on_line(const char* what) {
    if (!more_on_line()) fail_line_ends(what);
    return take_word();
  }
  int64_t integer(std::string_view token, const char* what) const {
    int64_t v = 0;
    if (parse_number(token, v) != std::errc()) fail_not_number(token, what, "an integer");
    return v;
  }
  // A number beyond double's range is taken as strtod takes it (see nearest_double).
  double real(std::string_view token, const char* what) const {
    double v = 0;
    const std::errc ec = parse_number(token, v);
    if (ec == std::errc::result_out_of_range) return nearest_double(token);
    if (ec != std::errc()) fail_not_number(token, what, "a number");
    return v;
  }
  int64_t next_integer(const char* what) { return integer(expect_word(what), what); }
  double next_real(const char* what) { return real(expect_word(what), what); }

  // A count from the file, refused unless the bytes left (and `unterminated`
  // more: a last record may lack its line end) could hold that many records
  // of at least `min_bytes` each, so that nothing absurd is allocated for it.
  uint64_t checked_count(int64_t n, uint64_t min_bytes, const std::string& what, uint64_t unterminated = 0) const;

 private:
  enum class Kind : uint8_t { word, space, newline, comment };
  Kind kind(char c) const { return kinds_[static_cast<unsigned char>(c)]; }

  // The loop works on a local pointer: with the position a member, every
  // step would store it (a char read may alias it).
  void skip(bool stop_at_newline) {
    const char* p = here();
    const char* end = text_.data() + text_.size();
    while (p < end) {
      const Kind k = kind(*p);
      if (k == Kind::word || (stop_at_newline && k == Kind::newline)) break;
      p = k == Kind::comment ? line_end(p) : p + 1;
    }
    pos_ = size_t(p - text_.data());
  }

  const char* line_end(const char* p) const {
    const char* end = text_.data() + text_.size();
    while (p < end && *p != '\n') ++p;
    return p;
  }

  std::string_view take_word() {
    const char* start = here();
    const char* end = text_.data() + text_.size();
    const char* p = start;
    while (p < end && kind(*p) == Kind::word) ++p;
    pos_ = size_t(p - text_.data());
    return {start, size_t(p - start)};
  }

  [[noreturn]] void fail_missing(const char* what) const;
  [[noreturn]] void fail_line_ends(const char* what) const;
  [[noreturn]] void fail_not_number(std::string_view token, const char* what, const char* kind) const;

  std::string_view text_;
  size_t pos_ = 0;
  std::array<Kind, 256> kinds_;
  std::string name_, context_;
  bool binary_ = false;
};

}  // namespace tetcast::io
