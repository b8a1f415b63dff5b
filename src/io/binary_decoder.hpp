#pragma once
// Fixed-size binary numbers as files store them: either byte order,
// unaligned, of a type a header may name at run time. The readers that
// meet binary data (legacy VTK, Gmsh, PLOT3D, VTK XML) decode through
// these, so that byte swaps, bit casts and bounds checks are written once.
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

namespace tetcast::io {

enum class ByteOrder : uint8_t { little, big };
inline constexpr ByteOrder kNativeOrder = std::endian::native == std::endian::big ? ByteOrder::big : ByteOrder::little;
inline constexpr ByteOrder kForeignOrder = kNativeOrder == ByteOrder::big ? ByteOrder::little : ByteOrder::big;

// The numbers a file can store (and a header name).
enum class NumberType : uint8_t { i8, u8, i16, u16, i32, u32, i64, u64, f32, f64 };

constexpr size_t number_size(NumberType t) {
  switch (t) {
    case NumberType::i8: case NumberType::u8: return 1;
    case NumberType::i16: case NumberType::u16: return 2;
    case NumberType::i32: case NumberType::u32: case NumberType::f32: return 4;
    default: return 8;
  }
}

constexpr bool is_real(NumberType t) { return t == NumberType::f32 || t == NumberType::f64; }

// Calls f(T{}) with T the C++ type of `t`: a run of values of a type known
// at run time then converts in a loop typed at compile time.
template <class F>
decltype(auto) with_number_type(NumberType t, F&& f) {
  switch (t) {
    case NumberType::i8: return f(int8_t{});
    case NumberType::u8: return f(uint8_t{});
    case NumberType::i16: return f(int16_t{});
    case NumberType::u16: return f(uint16_t{});
    case NumberType::i32: return f(int32_t{});
    case NumberType::u32: return f(uint32_t{});
    case NumberType::i64: return f(int64_t{});
    case NumberType::u64: return f(uint64_t{});
    case NumberType::f32: return f(float{});
    case NumberType::f64: break;
  }
  return f(double{});
}

// The unsigned integer of T's size, which holds T's bits.
template <class T>
using BitsOf = std::conditional_t<sizeof(T) == 1, uint8_t,
               std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>>;

// The one byte swap: the bytes of an unsigned integer reversed.
template <class U>
constexpr U byte_swap(U v) {
  static_assert(std::is_unsigned_v<U>);
  if constexpr (sizeof(U) == 1) return v;
  else if constexpr (sizeof(U) == 2) return __builtin_bswap16(v);
  else if constexpr (sizeof(U) == 4) return __builtin_bswap32(v);
  else return __builtin_bswap64(v);
}

// A T stored in `order` at p, which need not be aligned.
template <class T>
T load(const void* p, ByteOrder order) {
  BitsOf<T> bits;
  std::memcpy(&bits, p, sizeof bits);
  if (order != kNativeOrder) bits = byte_swap(bits);
  return std::bit_cast<T>(bits);
}

// Each of `count` values of `width` bytes (1, 2, 4 or 8) at p reversed in
// place. Copies in and out keep it free of alignment and aliasing
// assumptions; compilers turn the loop into vector shuffles.
inline void byte_swap_each(void* p, size_t count, size_t width) {
  auto run = [&](auto bits) {
    using U = decltype(bits);
    auto* at = static_cast<unsigned char*>(p);
    for (size_t i = 0; i < count; ++i, at += sizeof(U)) {
      U v;
      std::memcpy(&v, at, sizeof v);
      v = byte_swap(v);
      std::memcpy(at, &v, sizeof v);
    }
  };
  if (width == 2) run(uint16_t{});
  else if (width == 4) run(uint32_t{});
  else if (width == 8) run(uint64_t{});
}

// A number as another type, as C++ converts it, except that an unsigned
// value above a signed integer type's largest saturates there (a file's
// uint64 beyond int64 is too large for any count or index anyway).
template <class Out, class T>
constexpr Out convert_number(T v) {
  if constexpr (std::is_integral_v<Out> && std::is_signed_v<Out> && std::is_unsigned_v<T> && sizeof(T) >= sizeof(Out))
    return v > T(std::numeric_limits<Out>::max()) ? std::numeric_limits<Out>::max() : Out(v);
  else
    return static_cast<Out>(v);
}

// Numbers of one byte order in a run of bytes (a file or part of it). Every
// read is checked against the end; readers check the counts a header gives
// first, with messages of their own, so a failed check here is a reader's
// mistake more than a file's, and says where it happened.
class BinaryDecoder {
 public:
  // `name` (the file's path) starts messages; it must outlive the decoder.
  BinaryDecoder(std::string_view bytes, ByteOrder order, std::string_view name = {})
      : bytes_(bytes), order_(order), name_(name) {}

  size_t size() const { return bytes_.size(); }
  ByteOrder order() const { return order_; }

  // Whether `count` values of `width` bytes lie inside from `offset`.
  bool fits(uint64_t offset, uint64_t count, uint64_t width) const {
    return offset <= bytes_.size() && count <= (bytes_.size() - offset) / width;
  }

  template <class T>
  T at(size_t offset) const {
    check(offset, 1, sizeof(T));
    return load<T>(bytes_.data() + offset, order_);
  }

  // One value of run-time type `type` at `offset`, as Out.
  template <class Out>
  Out value_at(size_t offset, NumberType type) const {
    return with_number_type(type, [&](auto tag) { return convert_number<Out>(at<decltype(tag)>(offset)); });
  }

  // Calls sink(i, value) for the `count` values of `type` from `offset`,
  // each as Out: one bounds check and one type switch for the whole run.
  template <class Out, class Sink>
  void each(size_t offset, size_t count, NumberType type, Sink&& sink) const {
    check(offset, count, number_size(type));
    const char* p = bytes_.data() + offset;
    with_number_type(type, [&](auto tag) {
      using T = decltype(tag);
      // The byte order is tested once, not per value: each loop has it constant.
      if (order_ == kNativeOrder)
        for (size_t i = 0; i < count; ++i) sink(i, convert_number<Out>(load<T>(p + i * sizeof(T), kNativeOrder)));
      else
        for (size_t i = 0; i < count; ++i) sink(i, convert_number<Out>(load<T>(p + i * sizeof(T), kForeignOrder)));
    });
  }

 private:
  void check(uint64_t offset, uint64_t count, uint64_t width) const {
    if (!fits(offset, count, width)) fail_bounds(offset, count, width);
  }
  [[noreturn]] void fail_bounds(uint64_t offset, uint64_t count, uint64_t width) const;

  std::string_view bytes_;
  ByteOrder order_;
  std::string_view name_;
};

}  // namespace tetcast::io
