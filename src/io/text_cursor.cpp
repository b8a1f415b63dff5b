// The cold parts of the text cursor (see text_cursor.hpp): messages, and
// what a message needs (line numbers, printable text).
#include "io/text_cursor.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>

#include "tetcast/error.hpp"

namespace tetcast::io {

double nearest_double(std::string_view token) {
  return std::strtod(std::string(token).c_str(), nullptr);  // a copy: strtod wants the text to end
}

std::string printable(std::string_view text) {
  constexpr size_t kMax = 40;  // keeps messages readable for binary garbage
  std::string out;
  for (char c : text.substr(0, kMax)) out += c >= 32 && c < 127 ? c : '?';
  return text.size() > kMax ? out + "..." : out;
}

std::string quoted(std::string_view text) {
  std::string out = "\"";
  out += printable(text);
  return out += '"';
}

TextCursor::TextCursor(std::string_view text, const TextSyntax& syntax, std::string name)
    : text_(text), name_(std::move(name)) {
  kinds_.fill(Kind::word);
  for (char c : syntax.spaces) kinds_[static_cast<unsigned char>(c)] = Kind::space;
  for (char c : syntax.comments) kinds_[static_cast<unsigned char>(c)] = Kind::comment;
  kinds_['\n'] = Kind::newline;
}

std::string_view TextCursor::rest_of_line() {
  const size_t end = std::min(text_.find('\n', pos_), text_.size());
  std::string_view line = text_.substr(pos_, end - pos_);
  pos_ = std::min(end + 1, text_.size());
  while (!line.empty() && is_space(line.back())) line.remove_suffix(1);
  return line;
}

size_t TextCursor::line_at(size_t offset) const {
  const size_t end = std::min(offset, text_.size());
  return 1 + size_t(std::count(text_.begin(), text_.begin() + ptrdiff_t(end), '\n'));
}

std::string TextCursor::where_at(size_t offset) const {
  std::string where = name_.empty() ? std::string() : name_ + ": ";
  if (!context_.empty()) where += context_ + ", ";
  where += binary_ ? "byte " + std::to_string(offset) : "line " + std::to_string(line_at(offset));
  return where + ": ";
}

void TextCursor::fail_at(size_t offset, const std::string& what) const { throw Error(where_at(offset) + what); }

void TextCursor::fail_missing(const char* what) const {
  fail("file ends, expected " + std::string(what) + " (truncated)");
}

void TextCursor::fail_line_ends(const char* what) const { fail("the line ends, expected " + std::string(what)); }

// Said where the token starts: in binary data, a run of bytes that should
// have been a number can be long, and its start is what went wrong.
void TextCursor::fail_not_number(std::string_view token, const char* what, const char* kind) const {
  const auto start = reinterpret_cast<uintptr_t>(token.data()), base = reinterpret_cast<uintptr_t>(text_.data());
  const bool ours = start >= base && start - base <= text_.size();
  fail_at(ours ? size_t(start - base) : pos_, "expected " + std::string(what) + " (" + kind + "), found " + quoted(token));
}

uint64_t TextCursor::checked_count(int64_t n, uint64_t min_bytes, const std::string& what,
                                   uint64_t unterminated) const {
  if (n < 0) fail(what + " is negative (" + std::to_string(n) + ")");
  const uint64_t left = remaining() + unterminated;
  if (uint64_t(n) > left / min_bytes)
    fail(what + " is " + std::to_string(n) + " but only " + std::to_string(left) + " bytes are left, room for at most " +
         std::to_string(left / min_bytes) + " (wrong count or truncated)");
  return uint64_t(n);
}

}  // namespace tetcast::io
