#pragma once
// Decoding the <DataArray> elements of VTK XML files: ascii text, inline
// base64 ("binary") and appended data (raw or base64), with or without
// block compression (zlib, LZ4, LZMA), either byte order, 32- or 64-bit
// headers. Values are handed out in chunks of native, aligned values of
// the array's own type, so the caller converts them straight into its
// destination vectors with one tight loop per chunk.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "io/binary_decoder.hpp"
#include "tetcast/error.hpp"

namespace tetcast {
class FileContents;
}

namespace tetcast::io::vtkxml {

using ScalarType = NumberType;

// "Int8" .. "Float64" (and the old names "Char", "UChar", ...); nothing for
// String, Bit and unknown names.
std::optional<ScalarType> parse_scalar_type(std::string_view name);
const char* scalar_name(ScalarType t);

enum class Compressor : uint8_t { none, zlib, lz4, lzma };

// What the <VTKFile> element says about every array of the file.
struct FileEncoding {
  bool big_endian = false;
  bool header64 = false;  // header_type="UInt64"
  Compressor compressor = Compressor::none;
  bool has_appended = false;
  bool appended_base64 = false;
  std::string_view appended;  // the bytes after the '_' of <AppendedData>
  // The file they are in, read a slice at a time (raw values); may be null.
  const FileContents* file = nullptr;
};

enum class ArrayFormat : uint8_t { ascii, binary, appended };

struct ArrayRef {
  std::string what;  // for messages: "FILE: DataArray \"Points\" of Piece 0"
  ScalarType type = ScalarType::f64;
  ArrayFormat format = ArrayFormat::ascii;
  std::string_view text;  // the element's text (ascii, binary)
  uint64_t offset = 0;    // appended: where in the appended data
};

// A run of values: values[0 .. count) are array elements first .. first+count.
struct Chunk {
  ScalarType type;  // ascii text comes as i64, u64 or f64
  const void* values;
  uint64_t first;
  size_t count;
};

// Thrown for ascii text that is not numbers (the caller may skip the array).
class NonNumericText : public Error {
 public:
  using Error::Error;
};

// Decodes an array that must have exactly `expected` values. The counts,
// sizes and offsets the file gives are checked against the bytes there are
// (and against `expected`) first; then `sized()` is called once (allocate
// the destination now) and `sink` gets the values in order.
void decode_array(const FileEncoding& encoding, const ArrayRef& array, uint64_t expected,
                  const std::function<void()>& sized, const std::function<void(const Chunk&)>& sink);

// Calls f(const T* values, size_t n) with the chunk's values typed.
template <class F>
void visit_chunk(const Chunk& c, F&& f) {
  with_number_type(c.type, [&](auto tag) { f(static_cast<const decltype(tag)*>(c.values), c.count); });
}

}  // namespace tetcast::io::vtkxml
