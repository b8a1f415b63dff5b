// DataArray decoding for the VTK XML reader (see vtk_xml_arrays.hpp).
//
// Binary layouts, as VTK writes them (vtkXMLWriter / vtkXMLDataParser):
//  - uncompressed: one header integer (the byte count), then the bytes;
//  - compressed: nblocks, block size, last block size (0 = a full block),
//    the compressed size of each block, then the compressed blocks.
// Header integers are UInt32 or UInt64 (header_type) in the file's byte
// order. In base64 the header may be encoded on its own (ending in '='
// padding) or together with the data; the stream below decodes both.
#include "io/vtk_xml_arrays.hpp"

#include "io/file_contents.hpp"
#include "io/text_cursor.hpp"
#include "memory/memory_limit.hpp"

extern "C" {  // a C library whose header does not say so
#include <b64/cdecode.h>
}
#if TETCAST_HAVE_COMPRESSION
#include <lz4.h>
#include <lzma.h>
#include <libdeflate.h>
#endif
#include <memory>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace tetcast::io::vtkxml {

namespace {

struct TypeName {
  const char* name;
  ScalarType type;
};
constexpr TypeName kTypeNames[] = {
    {"Int8", ScalarType::i8},       {"UInt8", ScalarType::u8},     {"Int16", ScalarType::i16},
    {"UInt16", ScalarType::u16},    {"Int32", ScalarType::i32},    {"UInt32", ScalarType::u32},
    {"Int64", ScalarType::i64},     {"UInt64", ScalarType::u64},   {"Float32", ScalarType::f32},
    {"Float64", ScalarType::f64},   {"Char", ScalarType::i8},      {"UChar", ScalarType::u8},
    {"Short", ScalarType::i16},     {"UShort", ScalarType::u16},   {"Int", ScalarType::i32},
    {"UInt", ScalarType::u32},      {"Long", ScalarType::i64},     {"ULong", ScalarType::u64},
    {"Float", ScalarType::f32},     {"Double", ScalarType::f64},   {"IdType", ScalarType::i64},
};

[[noreturn]] void fail(const ArrayRef& a, const std::string& what) { throw Error(a.what + ": " + what); }

std::string str(uint64_t v) { return std::to_string(v); }

// ---------------------------------------------------------------- base64

// Base64 text decoded on demand. Whitespace is skipped; '=' padding ends a
// segment and the next one starts afresh (VTK encodes a header and its
// data separately). Anything else is refused.
class Base64Stream {
 public:
  Base64Stream(const ArrayRef& array, std::string_view text) : array_(array), text_(text) {}

  // Decoded bytes there can be at most in what is left.
  uint64_t max_remaining() const { return uint64_t(text_.size() - pos_) / 4 * 3 + 3 + pending_size_; }

  void read(uint8_t* out, size_t n) {
    while (n > 0 && pending_size_ > 0) {
      *out++ = pending_[pending_pos_++];
      --n;
      if (pending_pos_ == pending_size_) pending_size_ = pending_pos_ = 0;
    }
    while (n >= 3) {
      // The fast path: a run of whole quartets with no whitespace or padding.
      const size_t want = std::min<size_t>(n / 3 * 4, size_t(1) << 20);
      size_t run = 0;
      while (run < want && pos_ + run < text_.size() && is_alphabet(text_[pos_ + run])) ++run;
      if (pos_ + run < text_.size() && text_[pos_ + run] == '=') run = run >= 4 ? (run - 1) / 4 * 4 : 0;
      run = run / 4 * 4;
      if (run > 0) {
        base64_decodestate state;
        base64_init_decodestate(&state);
        const int got = base64_decode_block(text_.data() + pos_, int(run), reinterpret_cast<char*>(out), &state);
        if (got != int(run / 4 * 3)) fail(array_, "bad base64 data");
        pos_ += run;
        out += got;
        n -= size_t(got);
        continue;
      }
      const size_t got = quartet(out);
      out += got;
      n -= got;
    }
    if (n > 0) {
      pending_size_ = uint8_t(quartet(pending_.data()));
      pending_pos_ = 0;
      read(out, n);
    }
  }

 private:
  static bool is_alphabet(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '/';
  }
  static bool is_space(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

  // One quartet (skipping whitespace) into 1..3 bytes.
  size_t quartet(uint8_t* out) {
    char q[4];
    int k = 0;
    while (k < 4) {
      if (pos_ >= text_.size())
        fail(array_, "the base64 data ends early (truncated)");
      const char c = text_[pos_++];
      if (is_space(c)) continue;
      if (!is_alphabet(c) && c != '=')
        fail(array_, std::string("bad base64 data (the character '") + (c >= 32 && c < 127 ? std::string(1, c) : "\\x" + str(uint8_t(c))) + "')");
      q[k++] = c;
    }
    int pad = 0;
    if (q[3] == '=') pad = q[2] == '=' ? 2 : 1;
    if (q[0] == '=' || q[1] == '=' || (q[2] == '=' && q[3] != '=')) fail(array_, "bad base64 data (misplaced '=')");
    base64_decodestate state;
    base64_init_decodestate(&state);
    char full[4] = {q[0], q[1], pad == 2 ? 'A' : q[2], pad >= 1 ? 'A' : q[3]};
    char bytes[3];
    base64_decode_block(full, 4, bytes, &state);
    const size_t got = size_t(3 - pad);
    std::memcpy(out, bytes, got);
    return got;
  }

  const ArrayRef& array_;
  std::string_view text_;
  size_t pos_ = 0;
  std::array<uint8_t, 3> pending_{};
  uint8_t pending_size_ = 0, pending_pos_ = 0;
};

// ---------------------------------------------------------------- byte sources

// The bytes of one binary array: a view of raw appended data, or a base64
// stream. Views avoid copies where the bytes are in the mapped file.
class ByteSource {
 public:
  ByteSource(const ArrayRef& array, std::string_view raw) : array_(array), raw_(raw), is_raw_(true) {}
  ByteSource(const ArrayRef& array, Base64Stream* b64) : array_(array), b64_(b64), is_raw_(false) {}

  uint64_t max_remaining() const { return is_raw_ ? raw_.size() - pos_ : b64_->max_remaining(); }
  bool raw() const { return is_raw_; }

  void read(void* out, size_t n, const char* what) {
    if (n > max_remaining()) fail(array_, std::string("the data ends before ") + what + " (truncated)");
    if (is_raw_) {
      std::memcpy(out, raw_.data() + pos_, n);
      pos_ += n;
    } else {
      b64_->read(static_cast<uint8_t*>(out), n);
    }
  }
  // Raw only: n bytes in place.
  const uint8_t* view(size_t n, const char* what) {
    if (n > max_remaining()) fail(array_, std::string("the data ends before ") + what + " (truncated)");
    const uint8_t* p = reinterpret_cast<const uint8_t*>(raw_.data()) + pos_;
    pos_ += n;
    return p;
  }

 private:
  const ArrayRef& array_;
  std::string_view raw_;
  Base64Stream* b64_ = nullptr;
  bool is_raw_;
  size_t pos_ = 0;
};

ByteOrder byte_order(const FileEncoding& e) { return e.big_endian ? ByteOrder::big : ByteOrder::little; }

uint64_t read_header_int(ByteSource& in, const FileEncoding& e, const char* what) {
  char bytes[8];
  in.read(bytes, e.header64 ? 8 : 4, what);
  return e.header64 ? load<uint64_t>(bytes, byte_order(e)) : load<uint32_t>(bytes, byte_order(e));
}

// ---------------------------------------------------------------- conversion

// Bytes in, aligned native values out, in chunks. Elements may straddle the
// pieces fed in (compressed blocks need not end on an element).
class Converter {
 public:
  Converter(ScalarType type, ByteOrder order, const std::function<void(const Chunk&)>& sink)
      : type_(type), size_(number_size(type)), swap_(order != kNativeOrder && size_ > 1), sink_(sink) {}

  void feed(const uint8_t* p, size_t n) {
    if (carry_size_ > 0) {
      const size_t take = std::min(n, size_ - carry_size_);
      std::memcpy(carry_ + carry_size_, p, take);
      carry_size_ += take;
      p += take;
      n -= take;
      if (carry_size_ < size_) return;
      emit(carry_, size_);
      carry_size_ = 0;
    }
    const size_t whole = n / size_ * size_;
    for (size_t done = 0; done < whole;) {
      const size_t step = std::min(whole - done, sizeof buffer_);
      emit(p + done, step);
      done += step;
    }
    carry_size_ = n - whole;
    std::memcpy(carry_, p + whole, carry_size_);
  }
  bool complete() const { return carry_size_ == 0; }

 private:
  void emit(const uint8_t* p, size_t bytes) {
    std::memcpy(buffer_, p, bytes);
    const size_t count = bytes / size_;
    if (swap_) byte_swap_each(buffer_, count, size_);
    sink_(Chunk{type_, buffer_, next_, count});
    next_ += count;
  }

  ScalarType type_;
  size_t size_;
  bool swap_;
  const std::function<void(const Chunk&)>& sink_;
  uint64_t next_ = 0;
  alignas(8) uint8_t buffer_[32768];
  uint8_t carry_[8];
  size_t carry_size_ = 0;
};

void check_byte_count(const ArrayRef& a, uint64_t bytes, uint64_t expected) {
  const uint64_t size = number_size(a.type);
  if (expected > UINT64_MAX / size || bytes != expected * size)
    fail(a, "has " + str(bytes) + " bytes of data, but " + str(expected) + " " + scalar_name(a.type) +
                " values need " + (expected > UINT64_MAX / size ? std::string("more") : str(expected * size)) +
                " (wrong count)");
}

void decode_uncompressed(const FileEncoding& e, const ArrayRef& a, ByteSource& in, uint64_t expected,
                         const std::function<void()>& sized, const std::function<void(const Chunk&)>& sink) {
  const uint64_t bytes = read_header_int(in, e, "the header");
  check_byte_count(a, bytes, expected);
  if (bytes > in.max_remaining())
    fail(a, "the header announces " + str(bytes) + " bytes but only " + str(in.max_remaining()) +
                " are left in the file (truncated or offset past the data)");
  sized();
  Converter conv(a.type, byte_order(e), sink);
  if (in.raw()) {
    // A slice at a time from the file, each let go once converted.
    constexpr uint64_t kSlice = uint64_t(32) << 20;
    const uint8_t* values = in.view(bytes, "the values");
    for (uint64_t done = 0; done < bytes;) {
      const uint64_t step = std::min(bytes - done, kSlice);
      const std::string_view slice(reinterpret_cast<const char*>(values + done), size_t(step));
      if (e.file) e.file->read_in(slice);
      conv.feed(values + done, size_t(step));
      if (e.file) e.file->let_go(slice);
      done += step;
    }
    return;
  }
  std::vector<uint8_t> buffer(std::min<uint64_t>(bytes, 1 << 16));
  for (uint64_t done = 0; done < bytes;) {
    const size_t step = size_t(std::min<uint64_t>(bytes - done, buffer.size()));
    in.read(buffer.data(), step, "the values");
    conv.feed(buffer.data(), step);
    done += step;
  }
}

const char* compressor_name(Compressor c) {
  switch (c) {
    case Compressor::zlib: return "zlib";
    case Compressor::lz4: return "LZ4";
    case Compressor::lzma: return "LZMA";
    default: return "none";
  }
}

// The most a block can expand: zlib's deflate stays below 1032:1, LZ4 below
// 255:1; LZMA (xz) does a few thousand to one on long runs, so it gets a
// generous bound. A header claiming more is lying about sizes, and is
// refused before anything is allocated.
uint64_t max_expansion(Compressor c) {
  switch (c) {
    case Compressor::zlib: return 1032;
    case Compressor::lz4: return 256;
    default: return 8192;
  }
}

// `lzma_memory`: what the LZMA decoder may allocate (its dictionary, whose
// size the stream declares).
void decompress_block(const ArrayRef& a, Compressor c, uint64_t block, const uint8_t* in, size_t in_size,
                      uint8_t* out, size_t out_size, uint64_t lzma_memory) {
  const std::string where = "the " + std::string(compressor_name(c)) + " block " + str(block);
#if !TETCAST_HAVE_COMPRESSION
  (void)in, (void)in_size, (void)out, (void)out_size, (void)lzma_memory;
  fail(a, where + ": this build of tetcast reads no compressed arrays (configured with TETCAST_WITH_COMPRESSION=OFF)");
#else
  switch (c) {
    case Compressor::zlib: {
      // libdeflate reads the same zlib streams two to three times faster
      // than zlib's inflate, which bounds the read of compressed files.
      std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)> inflater(
          libdeflate_alloc_decompressor(), &libdeflate_free_decompressor);
      if (!inflater) fail(a, where + ": out of memory for the decompressor");
      size_t got = 0;
      const libdeflate_result rc = libdeflate_zlib_decompress(inflater.get(), in, in_size, out, out_size, &got);
      if (rc != LIBDEFLATE_SUCCESS || got != out_size)
        fail(a, where + " is corrupt (" +
                    (rc == LIBDEFLATE_SUCCESS ? "it decompresses to " + str(got) + " bytes instead of " + str(out_size)
                     : rc == LIBDEFLATE_INSUFFICIENT_SPACE ? std::string("it decompresses to more than ") + str(out_size) + " bytes"
                                                           : std::string("not a valid zlib stream")) +
                    ")");
      return;
    }
    case Compressor::lz4: {
      if (in_size > INT_MAX || out_size > INT_MAX) fail(a, where + " is larger than LZ4 allows");
      const int got = LZ4_decompress_safe(reinterpret_cast<const char*>(in), reinterpret_cast<char*>(out),
                                          int(in_size), int(out_size));
      if (got < 0 || size_t(got) != out_size)
        fail(a, where + " is corrupt" + (got >= 0 ? " (it decompresses to " + str(uint64_t(got)) + " bytes instead of " + str(out_size) + ")" : ""));
      return;
    }
    case Compressor::lzma: {
      uint64_t memlimit = std::max<uint64_t>(lzma_memory, 1);
      size_t in_pos = 0, out_pos = 0;
      const lzma_ret rc = lzma_stream_buffer_decode(&memlimit, 0, nullptr, in, &in_pos, in_size, out, &out_pos, out_size);
      if (rc == LZMA_MEMLIMIT_ERROR)
        fail(a, where + " needs more than " + memory::format_bytes(lzma_memory) +
                    " to decode (its dictionary), more than the memory limit leaves");
      if (rc != LZMA_OK || out_pos != out_size) fail(a, where + " is corrupt");
      return;
    }
    default: fail(a, "no compressor");
  }
#endif
}

void decode_compressed(const FileEncoding& e, const ArrayRef& a, ByteSource& in, uint64_t expected,
                       const std::function<void()>& sized, const std::function<void(const Chunk&)>& sink) {
  const uint64_t nblocks = read_header_int(in, e, "the compression header");
  const uint64_t block_size = read_header_int(in, e, "the compression header");
  const uint64_t last_size = read_header_int(in, e, "the compression header");
  const uint64_t hsize = e.header64 ? 8 : 4;
  if (nblocks > in.max_remaining() / hsize)
    fail(a, "the compression header claims " + str(nblocks) + " blocks; the file has room for " +
                str(in.max_remaining() / hsize) + " block sizes (truncated or corrupt)");
  if (last_size > block_size) fail(a, "the compression header's last block (" + str(last_size) + " bytes) is larger than its block size (" + str(block_size) + ")");
  const uint64_t last = last_size == 0 ? block_size : last_size;
  if (nblocks > 0 && block_size > 0 && nblocks - 1 > (UINT64_MAX - last) / block_size)
    fail(a, "the compression header claims more bytes than 2^64");
  const uint64_t total = nblocks == 0 ? 0 : (nblocks - 1) * block_size + last;
  check_byte_count(a, total, expected);
  std::vector<uint64_t> sizes(nblocks);
  uint64_t compressed_total = 0;
  for (uint64_t b = 0; b < nblocks; ++b) {
    sizes[b] = read_header_int(in, e, "the compressed block sizes");
    compressed_total += std::min<uint64_t>(sizes[b], UINT64_MAX / 2);
    if (compressed_total > in.max_remaining())
      fail(a, "the compressed blocks need " + str(compressed_total) + "+ bytes but only " + str(in.max_remaining()) +
                  " are left in the file (truncated or offset past the data)");
    const uint64_t out = b + 1 == nblocks ? last : block_size;
    if (out / max_expansion(e.compressor) > sizes[b] + 16)
      fail(a, "the " + std::string(compressor_name(e.compressor)) + " block " + str(b) + " claims " + str(out) +
                  " bytes from " + str(sizes[b]) + " compressed bytes, more than the compressor can produce (corrupt header)");
  }
  sized();
  Converter conv(a.type, byte_order(e), sink);
  // Blocks are independent: a batch of them (a few MiB) is decompressed in
  // parallel, then converted in order. A lone last block may be far smaller
  // than the block size, so the buffer is sized by what is really there.
  const uint64_t unit = std::min(block_size, total);
  const uint64_t batch = nblocks == 0 ? 1 : std::clamp<uint64_t>((uint64_t(4) << 20) / std::max<uint64_t>(unit, 1), 1, nblocks);
  // The block size is the file's: a block of gigabytes is counted first.
  const memory::TemporaryCharge buffers(a.what, (in.raw() ? 1 : 2) * batch * unit,
                                        "the decompressed blocks (" + str(unit) + " bytes each)");
  std::vector<uint8_t> out(static_cast<size_t>(batch * unit)), packed;
  // Each block decoded at once may take its own LZMA dictionary: VTK's
  // presets need at most 65 MiB, a file may ask for more.
  const uint64_t decoders = std::min<uint64_t>(batch, uint64_t(std::max(1, tbb::this_task_arena::max_concurrency())));
  const uint64_t lzma_memory = std::min<uint64_t>(uint64_t(256) << 20, memory::read_bytes_left() / decoders);
  const memory::TemporaryCharge dictionaries(
      a.what, e.compressor == Compressor::lzma ? decoders * lzma_memory : 0, "the LZMA decoders");
  std::vector<const uint8_t*> src(static_cast<size_t>(batch));
  for (uint64_t b0 = 0; b0 < nblocks; b0 += batch) {
    const uint64_t b1 = std::min(nblocks, b0 + batch);
    if (in.raw()) {
      for (uint64_t b = b0; b < b1; ++b) src[b - b0] = in.view(size_t(sizes[b]), "a compressed block");
    } else {
      size_t bytes = 0;
      for (uint64_t b = b0; b < b1; ++b) bytes += size_t(sizes[b]);
      packed.resize(bytes);
      size_t at = 0;
      for (uint64_t b = b0; b < b1; ++b) {
        in.read(packed.data() + at, size_t(sizes[b]), "a compressed block");
        src[b - b0] = packed.data() + at;
        at += size_t(sizes[b]);
      }
    }
    auto one = [&](uint64_t b) {
      const size_t out_size = size_t(b + 1 == nblocks ? last : block_size);
      decompress_block(a, e.compressor, b, src[b - b0], size_t(sizes[b]), out.data() + (b - b0) * unit, out_size,
                       lzma_memory);
    };
    if (b1 - b0 == 1) one(b0);
    else tbb::parallel_for(b0, b1, one);
    for (uint64_t b = b0; b < b1; ++b) conv.feed(out.data() + (b - b0) * unit, size_t(b + 1 == nblocks ? last : block_size));
  }
}

// ---------------------------------------------------------------- ascii

void decode_ascii(const ArrayRef& a, uint64_t expected, const std::function<void()>& sized,
                  const std::function<void(const Chunk&)>& sink) {
  const std::string_view t = a.text;
  // Every value takes at least one character and a separator.
  if (expected > 0 && expected - 1 > t.size() / 2)
    fail(a, "has room for at most " + str(t.size() / 2 + 1) + " ascii values, " + str(expected) + " are needed (wrong count or truncated)");
  const bool real = a.type == ScalarType::f32 || a.type == ScalarType::f64;
  const bool unsigned64 = a.type == ScalarType::u64;
  const ScalarType out_type = real ? ScalarType::f64 : unsigned64 ? ScalarType::u64 : ScalarType::i64;
  // The largest magnitude the array's type holds: values beyond it (and
  // infinities) are refused, NaN is left to the array's users.
  const double max_real = a.type == ScalarType::f32 ? double(std::numeric_limits<float>::max())
                                                    : std::numeric_limits<double>::max();
  constexpr size_t kChunk = 4096;
  union {
    double f[kChunk];
    int64_t i[kChunk];
    uint64_t u[kChunk];
  } buf;
  size_t filled = 0;
  uint64_t count = 0, first = 0;
  bool announced = false;
  auto flush = [&] {
    if (!announced) sized(), announced = true;
    sink(Chunk{out_type, real ? static_cast<const void*>(buf.f) : unsigned64 ? static_cast<const void*>(buf.u) : buf.i,
               first, filled});
    first += filled;
    filled = 0;
  };
  TextCursor words(t);
  while (true) {
    const std::string_view token = words.word();
    if (token.empty()) break;
    if (count == expected) fail(a, "has more than the " + str(expected) + " values expected (wrong count)");
    std::errc ec;
    if (real) {
      double& v = buf.f[filled];
      ec = parse_number(token, v);
      // Too small (subnormal or below): its nearest double, as strtod
      // gives it. Too large: refused, like the other readers do (read as
      // 0 it would be a silently wrong value).
      if (ec == std::errc::result_out_of_range) {
        v = nearest_double(token);
        ec = std::errc();
      }
      if (ec == std::errc() && !(std::abs(v) <= max_real) && !std::isnan(v))
        fail(a, "ascii value " + str(count) + " " + quoted(token) + " is out of the range of " + scalar_name(a.type) +
                    " (its magnitude is above " + (a.type == ScalarType::f32 ? "3.4e38" : "1.8e308") + ")");
    } else if (unsigned64) {
      ec = parse_number(token, buf.u[filled]);
    } else {
      ec = parse_number(token, buf.i[filled]);
    }
    if (ec != std::errc()) {
      if (count == 0 && ec != std::errc::result_out_of_range)
        throw NonNumericText(a.what + ": the ascii value " + quoted(token) + " is not a number");
      fail(a, "ascii value " + str(count) + " " + quoted(token) + " is not a " + scalar_name(a.type) + " number");
    }
    ++count;
    if (++filled == kChunk) flush();
  }
  if (count != expected) fail(a, "has " + str(count) + " ascii values, " + str(expected) + " are expected (wrong count)");
  if (filled > 0 || !announced) flush();
}

}  // namespace

std::optional<ScalarType> parse_scalar_type(std::string_view name) {
  for (const TypeName& t : kTypeNames)
    if (name == t.name) return t.type;
  return std::nullopt;
}

const char* scalar_name(ScalarType t) {
  for (const TypeName& n : kTypeNames)
    if (n.type == t) return n.name;
  return "?";
}

void decode_array(const FileEncoding& e, const ArrayRef& a, uint64_t expected, const std::function<void()>& sized,
                  const std::function<void(const Chunk&)>& sink) {
  if (a.format == ArrayFormat::ascii) return decode_ascii(a, expected, sized, sink);
  std::optional<Base64Stream> b64;
  std::optional<ByteSource> in;
  if (a.format == ArrayFormat::binary) {
    b64.emplace(a, a.text);
    in.emplace(a, &*b64);
  } else {
    if (!e.has_appended) fail(a, "is appended, but the file has no <AppendedData>");
    if (a.offset >= e.appended.size())
      fail(a, "offset " + str(a.offset) + " is past the end of the appended data (" + str(e.appended.size()) + " bytes)");
    const std::string_view rest = e.appended.substr(size_t(a.offset));
    if (e.appended_base64) {
      b64.emplace(a, rest);
      in.emplace(a, &*b64);
    } else {
      in.emplace(a, rest);
    }
  }
  if (e.compressor == Compressor::none) decode_uncompressed(e, a, *in, expected, sized, sink);
  else decode_compressed(e, a, *in, expected, sized, sink);
}

}  // namespace tetcast::io::vtkxml
