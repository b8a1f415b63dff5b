// Vector types and operations for the kernels of one instruction set.
//
// Included only by the kernels' -inl headers (kernels_impl.hpp), in a
// kernels_<isa>.cpp file that defines TETCAST_KERNEL_ISA as one name of the table (tetcast/isa_table.def):
// every function here lives in that namespace, so the copies compiled with
// different flags never merge at link time. The types are GCC vector
// extensions of kLanes lanes (plain arithmetic and compares map to the
// instruction set the file is compiled for); what the extensions have no
// operation for is here, once per instruction set, keyed on kIsa: mask
// bits, gathers, row loads and transposes, table reads by permutes or byte
// look-ups, compress stores, fused multiply-add, sqrt. The kernels use only
// these, so they are written once for every instruction set; a new one adds
// its section below (docs/design.md, "Packet kernels").
#pragma once
#include <cstdint>

#include "simd/packet_kernels.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace tetcast::simd::TETCAST_KERNEL_ISA {

inline constexpr Isa kIsa = Isa::TETCAST_KERNEL_ISA;
inline constexpr int kLanes = isa_lanes(kIsa);

template <int W>
struct Pack {
  static_assert(W == kLanes, "the kernels of one instruction set use its width only");
  typedef float F __attribute__((vector_size(4 * W)));
  typedef int32_t I __attribute__((vector_size(4 * W)));  // also masks: -1 or 0
};

template <class V, class S>
inline V splat(S x) {
  return V{} + x;
}

template <class V>
inline V lane_index() {
  V v{};
  for (int k = 0; k < int(sizeof(V) / 4); ++k) v[k] = k;
  return v;
}

template <class V>
inline V vmin(V a, V b) {
  return a < b ? a : b;
}
template <class V>
inline V vmax(V a, V b) {
  return a > b ? a : b;
}

// A table of 16 bytes, read per lane by lut16.
struct ByteTable16 {
  uint8_t v[16];
};

// The row numbers of load_rows4, one per lane, taken out of the vector
// once for every table read at them. Through memory: 16 scalar loads are
// cheaper than extracting lanes.
template <int W>
struct RowIndex {
  alignas(64) int32_t at[W];
  RowIndex() = default;
  explicit RowIndex(typename Pack<W>::I idx) {
    __builtin_memcpy(at, &idx, sizeof at);  // (one aligned vector store)
    asm("" : "+m"(at));  // keeps GCC from turning the loads back into extracts
  }
};

#if defined(__x86_64__)
// ---------------------------------------------------------------------------
// x86-64: sse4 (4 lanes), avx2 (8), avx512 (16).
static_assert(kIsa == Isa::sse4 || kIsa == Isa::avx2 || kIsa == Isa::avx512);

// What the kernels' tuning depends on: 32 vector registers (AVX-512) or 16,
// and whether a block's hits are appended by compress stores.
inline constexpr int kVectorRegisters = kIsa == Isa::avx512 ? 32 : 16;
inline constexpr bool kCompressStore = kIsa == Isa::avx512;

// One bit per lane of a mask.
template <int W>
inline uint32_t mask_bits(typename Pack<W>::I m) {
  if constexpr (kIsa == Isa::avx512) return _mm512_movepi32_mask(__m512i(m));
  else if constexpr (kIsa == Isa::avx2) return uint32_t(_mm256_movemask_ps(__m256(m)));
  else return uint32_t(_mm_movemask_ps(__m128(m)));
}

// base[idx[k]] for every lane (SSE4 has no gather instruction). The
// masked forms with a zero source break the dependency on the old
// register contents (and GCC 12's uninitialised-value warning).
template <int W>
inline typename Pack<W>::F gather(const float* base, typename Pack<W>::I idx) {
  if constexpr (kIsa == Isa::avx512)
    return typename Pack<W>::F(_mm512_mask_i32gather_ps(_mm512_setzero_ps(), 0xFFFF, __m512i(idx), base, 4));
  else if constexpr (kIsa == Isa::avx2)
    return typename Pack<W>::F(_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, __m256i(idx),
                                                        _mm256_castsi256_ps(_mm256_set1_epi32(-1)), 4));
  else return typename Pack<W>::F{base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]};
}

template <int W>
inline typename Pack<W>::I gather(const uint32_t* base, typename Pack<W>::I idx) {
  const int* b = reinterpret_cast<const int*>(base);
  if constexpr (kIsa == Isa::avx512)
    return typename Pack<W>::I(_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), 0xFFFF, __m512i(idx), b, 4));
  else if constexpr (kIsa == Isa::avx2)
    return typename Pack<W>::I(_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), b, __m256i(idx),
                                                           _mm256_set1_epi32(-1), 4));
  else return typename Pack<W>::I{b[idx[0]], b[idx[1]], b[idx[2]], b[idx[3]]};
}

// Four vectors (__m512, __m256 or __m128) transposed within each group of
// 4 floats (each 128-bit lane): afterwards element r of group g of t[c] is
// what element c of group g of t[r] was.
template <class V>
inline void transpose_groups(V t[4]) {
  if constexpr (sizeof(V) == 64) {
    // (the maskz unpacks: GCC 12 warns about the plain ones' undefined source)
    const V u0 = _mm512_maskz_unpacklo_ps(0xFFFF, t[0], t[1]), u1 = _mm512_maskz_unpackhi_ps(0xFFFF, t[0], t[1]);
    const V u2 = _mm512_maskz_unpacklo_ps(0xFFFF, t[2], t[3]), u3 = _mm512_maskz_unpackhi_ps(0xFFFF, t[2], t[3]);
    t[0] = _mm512_shuffle_ps(u0, u2, 0x44);
    t[1] = _mm512_shuffle_ps(u0, u2, 0xEE);
    t[2] = _mm512_shuffle_ps(u1, u3, 0x44);
    t[3] = _mm512_shuffle_ps(u1, u3, 0xEE);
  } else if constexpr (sizeof(V) == 32) {
    const V u0 = _mm256_unpacklo_ps(t[0], t[1]), u1 = _mm256_unpackhi_ps(t[0], t[1]);
    const V u2 = _mm256_unpacklo_ps(t[2], t[3]), u3 = _mm256_unpackhi_ps(t[2], t[3]);
    t[0] = _mm256_shuffle_ps(u0, u2, 0x44);
    t[1] = _mm256_shuffle_ps(u0, u2, 0xEE);
    t[2] = _mm256_shuffle_ps(u1, u3, 0x44);
    t[3] = _mm256_shuffle_ps(u1, u3, 0xEE);
  } else {
    _MM_TRANSPOSE4_PS(t[0], t[1], t[2], t[3]);
  }
}

// Four consecutive floats per lane, rows[4 idx[k] + c] for c = 0..3, as
// four vectors: one 16-byte load per lane and a transpose, which is
// cheaper than four gathers (a 16-lane gather costs about 20 cycles of
// throughput on Zen 5).
template <int W>
inline void load_rows4(const float* rows, const RowIndex<W>& index, typename Pack<W>::F out[4]) {
  using F = typename Pack<W>::F;
  const int32_t* at = index.at;
  if constexpr (kIsa == Isa::avx512) {
    __m512 t[4];
    for (int k = 0; k < 4; ++k) {
      t[k] = _mm512_zextps128_ps512(_mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k]))));
      t[k] = _mm512_insertf32x4(t[k], _mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k + 4]))), 1);
      t[k] = _mm512_insertf32x4(t[k], _mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k + 8]))), 2);
      t[k] = _mm512_insertf32x4(t[k], _mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k + 12]))), 3);
    }
    transpose_groups(t);
    for (int c = 0; c < 4; ++c) out[c] = F(t[c]);
  } else if constexpr (kIsa == Isa::avx2) {
    __m256 t[4];
    for (int k = 0; k < 4; ++k) {
      t[k] = _mm256_zextps128_ps256(_mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k]))));
      t[k] = _mm256_insertf128_ps(t[k], _mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k + 4]))), 1);
    }
    transpose_groups(t);
    for (int c = 0; c < 4; ++c) out[c] = F(t[c]);
  } else {
    __m128 t[4];
    for (int k = 0; k < 4; ++k) t[k] = _mm_loadu_ps(rows + 4 * size_t(uint32_t(at[k])));
    transpose_groups(t);
    for (int c = 0; c < 4; ++c) out[c] = F(t[c]);
  }
}

// Eight consecutive words per lane, rows[8 idx[k] + c] for c = 0..7: one
// 32-byte load per lane and a transpose (half the loads of two
// load_rows4 on the row's halves).
template <int W>
inline void load_rows8(const uint32_t* words, const RowIndex<W>& index, typename Pack<W>::I out[8]) {
  using I = typename Pack<W>::I;
  const float* rows = reinterpret_cast<const float*>(words);
  const int32_t* at = index.at;
  if constexpr (kIsa == Isa::avx512) {
    // t[k], k < 4: rows k | k + 4; k >= 4: rows k + 4 | k + 8 (a row in
    // each 256-bit half). The masked load and the zero-masked insert and
    // shuffle: GCC 12 warns about the plain forms' undefined sources.
    __m512 t[8];
    for (int k = 0; k < 8; ++k) {
      const int lo = k < 4 ? k : k + 4;
      const __m512 low = _mm512_maskz_loadu_ps(0x00FF, rows + 8 * size_t(uint32_t(at[lo])));
      t[k] = _mm512_maskz_insertf32x8(0xFFFF, low, _mm256_loadu_ps(rows + 8 * size_t(uint32_t(at[lo + 4]))), 1);
    }
    transpose_groups(t);
    transpose_groups(t + 4);
    // t[c] (c < 4) holds field c in its 128-bit lanes 0 and 2, field c + 4
    // in lanes 1 and 3, for rows 0-3 and 4-7; t[c + 4] the same for 8-15.
    for (int c = 0; c < 4; ++c) {
      out[c] = I(_mm512_castps_si512(_mm512_maskz_shuffle_f32x4(0xFFFF, t[c], t[c + 4], 0x88)));
      out[c + 4] = I(_mm512_castps_si512(_mm512_maskz_shuffle_f32x4(0xFFFF, t[c], t[c + 4], 0xDD)));
    }
  } else if constexpr (kIsa == Isa::avx2) {
    __m256 t[8];
    for (int k = 0; k < 8; ++k) t[k] = _mm256_loadu_ps(rows + 8 * size_t(uint32_t(at[k])));
    transpose_groups(t);
    transpose_groups(t + 4);
    // t[c] (c < 4): field c in its low half and c + 4 in its high half, for
    // rows 0-3; t[c + 4] the same for rows 4-7.
    for (int c = 0; c < 4; ++c) {
      out[c] = I(_mm256_castps_si256(_mm256_permute2f128_ps(t[c], t[c + 4], 0x20)));
      out[c + 4] = I(_mm256_castps_si256(_mm256_permute2f128_ps(t[c], t[c + 4], 0x31)));
    }
  } else {
    for (int half = 0; half < 2; ++half) {
      __m128 t[4];
      for (int k = 0; k < 4; ++k) t[k] = _mm_loadu_ps(rows + 8 * size_t(uint32_t(at[k])) + 4 * half);
      transpose_groups(t);
      for (int c = 0; c < 4; ++c) out[4 * half + c] = I(_mm_castps_si128(t[c]));
    }
  }
}

// A small table (n entries) read per lane: from registers by permutes
// where it fits 32 entries (two vectors of 16, four of 8: a transfer
// function of a ParaView colour map has 10 to 30 points), else by a
// gather (SSE4 always).
template <int W>
struct SmallTable {
  static constexpr int kRegisters = kIsa == Isa::avx512 ? 2 : kIsa == Isa::avx2 ? 4 : 0;
  typename Pack<W>::F reg[kRegisters > 0 ? kRegisters : 1]{};
  const float* data = nullptr;
  int registers = 0;  // in use; 0: read by gathers

  SmallTable() = default;
  SmallTable(const float* table, int n) : data(table) {
    if (n > kRegisters * W) return;
    registers = (n + W - 1) / W;
    for (int k = 0; k < n; ++k) reg[k / W][k % W] = table[k];
  }
  typename Pack<W>::F operator[](typename Pack<W>::I idx) const {
    using F = typename Pack<W>::F;
    if constexpr (kIsa == Isa::avx512) {
      if (registers == 1) return F(_mm512_maskz_permutexvar_ps(0xFFFF, __m512i(idx), __m512(reg[0])));
      if (registers == 2)  // bit 4 of the index picks the vector
        return F(_mm512_maskz_permutex2var_ps(0xFFFF, __m512(reg[0]), __m512i(idx), __m512(reg[1])));
    } else if constexpr (kIsa == Isa::avx2) {
      if (registers > 0) {
        F r = F(_mm256_permutevar8x32_ps(__m256(reg[0]), __m256i(idx)));
        for (int k = 1; k < registers; ++k) {
          const F part = F(_mm256_permutevar8x32_ps(__m256(reg[k]), __m256i(idx)));
          r = (idx >> 3) == k ? part : r;
        }
        return r;
      }
    }
    return gather<W>(data, idx);
  }
};

// table.v[index] in every lane, for indices 0..15 and values 0..3. AVX2
// and SSE4: one byte shuffle (the table in every 128-bit part; the high
// control bit zeroes the lane's upper bytes). AVX-512: the table as 2-bit
// fields of one word, shifted by a per-lane count. (Measured in the walk:
// SSE4, which has no per-lane shift, lost a fifth of its speed to shifts;
// AVX-512's exact walk was 4-6% faster with them than with the shuffle,
// AVX2's the same either way.)
template <int W>
inline typename Pack<W>::I lut16(const ByteTable16& table, typename Pack<W>::I index) {
  using I = typename Pack<W>::I;
  if constexpr (kIsa == Isa::avx512) {
    uint32_t word = 0;  // (a constant: the tables are)
    for (int x = 0; x < 16; ++x) word |= uint32_t(table.v[x] & 3) << (2 * x);
    return (splat<I>(int32_t(word)) >> (index + index)) & 3;  // (arithmetic: still the field at x = 15)
  } else {
    const __m128i t = _mm_loadu_si128(reinterpret_cast<const __m128i*>(table.v));
    const I control = index | int32_t(0x80808000u);
    if constexpr (kIsa == Isa::avx2) return I(_mm256_shuffle_epi8(_mm256_broadcastsi128_si256(t), __m256i(control)));
    else return I(_mm_shuffle_epi8(t, __m128i(control)));
  }
}

// a * b + c in one rounding where the instruction set has it. The library
// is built without contraction (-ffp-contract=off: the exact predicates
// need every product rounded), so the polynomial chains ask for it here.
template <int W>
inline typename Pack<W>::F vfma(typename Pack<W>::F a, typename Pack<W>::F b, typename Pack<W>::F c) {
  if constexpr (kIsa == Isa::avx512) return typename Pack<W>::F(_mm512_fmadd_ps(__m512(a), __m512(b), __m512(c)));
  else if constexpr (kIsa == Isa::avx2) return typename Pack<W>::F(_mm256_fmadd_ps(__m256(a), __m256(b), __m256(c)));
  else return a * b + c;
}

template <int W>
inline typename Pack<W>::F vsqrt(typename Pack<W>::F x) {
  if constexpr (kIsa == Isa::avx512) return typename Pack<W>::F(_mm512_maskz_sqrt_ps(0xFFFF, __m512(x)));
  else if constexpr (kIsa == Isa::avx2) return typename Pack<W>::F(_mm256_sqrt_ps(__m256(x)));
  else return typename Pack<W>::F(_mm_sqrt_ps(__m128(x)));
}

// The lanes of `bits`, in lane order, appended as {double(depth), face}
// entries and pixels (see tile_hits); returns how many. AVX-512 packs them
// by compress instructions, without a loop over the hits, and writes
// whole vectors: up to kTileHitSlack entries and pixels beyond the last.
template <int W>
inline uint32_t append_lanes(uint32_t bits, typename Pack<W>::F depth, typename Pack<W>::I pixel, uint32_t face,
                             PixelEntry* entries, uint16_t* pixels) {
  if constexpr (kIsa == Isa::avx512) {
    const __mmask16 m = __mmask16(bits);
    const __m512i packed_pixel = _mm512_maskz_compress_epi32(m, __m512i(pixel));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(pixels), _mm512_cvtepi32_epi16(packed_pixel));
    const __m512 packed_depth = _mm512_maskz_compress_ps(m, __m512(depth));
    // {depth, face} pairs: a double, then the face in the low half of the
    // next eight bytes (the struct's padding written as zero).
    const __m512d faces = _mm512_castsi512_pd(_mm512_set1_epi64(int64_t(face)));
    const __m512i first4 = _mm512_setr_epi64(0, 8, 1, 8, 2, 8, 3, 8), last4 = _mm512_setr_epi64(4, 8, 5, 8, 6, 8, 7, 8);
    double* out = reinterpret_cast<double*>(entries);
    const __m512d d[2] = {_mm512_cvtps_pd(_mm512_castps512_ps256(packed_depth)),
                          _mm512_cvtps_pd(_mm512_extractf32x8_ps(packed_depth, 1))};
    for (int h = 0; h < 2; ++h) {  // (all sixteen, not a branch on the count)
      _mm512_storeu_pd(out + 16 * h, _mm512_permutex2var_pd(d[h], first4, faces));
      _mm512_storeu_pd(out + 16 * h + 8, _mm512_permutex2var_pd(d[h], last4, faces));
    }
    return uint32_t(__builtin_popcount(bits));
  } else {
    uint32_t n = 0;
    while (bits) {
      const int k = __builtin_ctz(bits);
      bits &= bits - 1;
      entries[n] = {double(depth[k]), face};
      pixels[n++] = uint16_t(pixel[k]);
    }
    return n;
  }
}
static_assert(sizeof(PixelEntry) == 16 && kTileHitSlack >= 16);

#elif defined(__aarch64__)
// ---------------------------------------------------------------------------
// arm64: neon (4 lanes; every arm64 CPU has it). 32 vector registers, no
// compress store, no gather (lane by lane), byte table look-ups (TBL).
static_assert(kIsa == Isa::neon);

inline constexpr int kVectorRegisters = 32;
inline constexpr bool kCompressStore = false;

template <int W>
inline uint32_t mask_bits(typename Pack<W>::I m) {
  // The sign bit of lane k moved to bit k, then summed across.
  const uint32x4_t sign = vshrq_n_u32(vreinterpretq_u32_s32(int32x4_t(m)), 31);
  const int32x4_t place = {0, 1, 2, 3};
  return vaddvq_u32(vshlq_u32(sign, place));
}

template <int W>
inline typename Pack<W>::F gather(const float* base, typename Pack<W>::I idx) {
  return typename Pack<W>::F{base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]};
}

template <int W>
inline typename Pack<W>::I gather(const uint32_t* base, typename Pack<W>::I idx) {
  const int* b = reinterpret_cast<const int*>(base);
  return typename Pack<W>::I{b[idx[0]], b[idx[1]], b[idx[2]], b[idx[3]]};
}

// Four vectors of 4 floats transposed: element r of t[c] becomes what
// element c of t[r] was (pairs by TRN on floats, then on doubles).
inline void transpose4(float32x4_t t[4]) {
  const float32x4_t p0 = vtrn1q_f32(t[0], t[1]), p1 = vtrn2q_f32(t[0], t[1]);
  const float32x4_t p2 = vtrn1q_f32(t[2], t[3]), p3 = vtrn2q_f32(t[2], t[3]);
  const auto d = [](float32x4_t v) { return vreinterpretq_f64_f32(v); };
  t[0] = vreinterpretq_f32_f64(vtrn1q_f64(d(p0), d(p2)));
  t[1] = vreinterpretq_f32_f64(vtrn1q_f64(d(p1), d(p3)));
  t[2] = vreinterpretq_f32_f64(vtrn2q_f64(d(p0), d(p2)));
  t[3] = vreinterpretq_f32_f64(vtrn2q_f64(d(p1), d(p3)));
}

template <int W>
inline void load_rows4(const float* rows, const RowIndex<W>& index, typename Pack<W>::F out[4]) {
  float32x4_t t[4];
  for (int k = 0; k < 4; ++k) t[k] = vld1q_f32(rows + 4 * size_t(uint32_t(index.at[k])));
  transpose4(t);
  for (int c = 0; c < 4; ++c) out[c] = typename Pack<W>::F(t[c]);
}

template <int W>
inline void load_rows8(const uint32_t* words, const RowIndex<W>& index, typename Pack<W>::I out[8]) {
  const float* rows = reinterpret_cast<const float*>(words);
  for (int half = 0; half < 2; ++half) {
    float32x4_t t[4];
    for (int k = 0; k < 4; ++k) t[k] = vld1q_f32(rows + 8 * size_t(uint32_t(index.at[k])) + 4 * half);
    transpose4(t);
    for (int c = 0; c < 4; ++c) out[4 * half + c] = typename Pack<W>::I(vreinterpretq_s32_f32(t[c]));
  }
}

// A small table read per lane: up to 16 entries from four registers by one
// byte look-up (TBL over 64 bytes), else lane by lane.
template <int W>
struct SmallTable {
  static constexpr int kRegisters = 4;
  float32x4_t reg[kRegisters]{};
  const float* data = nullptr;
  int registers = 0;  // in use; 0: read lane by lane

  SmallTable() = default;
  SmallTable(const float* table, int n) : data(table) {
    if (n > kRegisters * W) return;
    registers = (n + W - 1) / W;
    for (int k = 0; k < n; ++k) reg[k / W][k % W] = table[k];
  }
  typename Pack<W>::F operator[](typename Pack<W>::I idx) const {
    using I = typename Pack<W>::I;
    if (registers > 0) {
      // Entry idx is bytes 4 idx .. 4 idx + 3 of the four registers.
      const I bytes = (idx << 2) * 0x01010101 + 0x03020100;
      const uint8x16x4_t t = {{vreinterpretq_u8_f32(reg[0]), vreinterpretq_u8_f32(reg[1]),
                               vreinterpretq_u8_f32(reg[2]), vreinterpretq_u8_f32(reg[3])}};
      return typename Pack<W>::F(vreinterpretq_f32_u8(vqtbl4q_u8(t, vreinterpretq_u8_s32(int32x4_t(bytes)))));
    }
    return gather<W>(data, idx);
  }
};

// table.v[index] in every lane, for indices 0..15: one byte look-up (TBL),
// the lane's upper bytes out of range and so zero.
template <int W>
inline typename Pack<W>::I lut16(const ByteTable16& table, typename Pack<W>::I index) {
  using I = typename Pack<W>::I;
  const I control = index | int32_t(0x80808000u);
  return I(vreinterpretq_s32_u8(vqtbl1q_u8(vld1q_u8(table.v), vreinterpretq_u8_s32(int32x4_t(control)))));
}

template <int W>
inline typename Pack<W>::F vfma(typename Pack<W>::F a, typename Pack<W>::F b, typename Pack<W>::F c) {
  return typename Pack<W>::F(vfmaq_f32(float32x4_t(c), float32x4_t(a), float32x4_t(b)));
}

template <int W>
inline typename Pack<W>::F vsqrt(typename Pack<W>::F x) {
  return typename Pack<W>::F(vsqrtq_f32(float32x4_t(x)));
}

template <int W>
inline uint32_t append_lanes(uint32_t bits, typename Pack<W>::F depth, typename Pack<W>::I pixel, uint32_t face,
                             PixelEntry* entries, uint16_t* pixels) {
  uint32_t n = 0;
  while (bits) {
    const int k = __builtin_ctz(bits);
    bits &= bits - 1;
    entries[n] = {double(depth[k]), face};
    pixels[n++] = uint16_t(pixel[k]);
  }
  return n;
}

#else
#error "no packet kernels for this architecture: see tetcast/isa_table.def"
#endif

// x^p for x in [0, 1] and p >= 0 (the specular term of Blinn-Phong), as
// 2^(p log2 x), each a short series: against pow in double, for x from
// 1e-6 to 1 and p from 1 to 128, within 1.9e-7 absolute (relative 1.1e-5
// at p = 128, where p log2 x in float rounds so); 0 at x = 0 and below.
// Written once for every instruction set with the extensions' casts (bits)
// and conversions.
template <int W>
inline typename Pack<W>::F vpow01(typename Pack<W>::F x, float p) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  // log2 x = e + log2 m, m in [sqrt(1/2), sqrt(2)); with t = (m-1)/(m+1),
  // ln m = 2 (t + t^3/3 + t^5/5 + ...), |t| <= 0.172.
  const I bits = I(x);
  I e = ((bits >> 23) & 0xff) - 127;
  F m = F((bits & 0x7fffff) | 0x3f800000);
  const I high = m > 1.41421356f;
  m = high ? m * 0.5f : m;
  e -= high;  // (a true mask is -1)
  const F t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
  F series = vfma<W>(t2, splat<F>(1.0f / 9), splat<F>(1.0f / 7));
  series = vfma<W>(series, t2, splat<F>(1.0f / 5));
  series = vfma<W>(series, t2, splat<F>(1.0f / 3));
  series = vfma<W>(series, t2, splat<F>(1.0f));
  const F log2_x = __builtin_convertvector(e, F) + t * series * 2.88539008f;  // 2 / ln 2
  // 2^y = 2^n 2^f with n near y, f in [-0.5, 0.5]: the exponential's
  // series to f^6; below 2^-126 the result is 0 to the shading.
  const F y = vmax(log2_x * p, splat<F>(-126.0f));
  const I n = __builtin_convertvector(y - 0.5f, I);  // (y <= 0 up to rounding: truncation rounds)
  const F f = (y - __builtin_convertvector(n, F)) * 0.693147181f;
  F exp_f = vfma<W>(f, splat<F>(1.0f / 720), splat<F>(1.0f / 120));
  exp_f = vfma<W>(exp_f, f, splat<F>(1.0f / 24));
  exp_f = vfma<W>(exp_f, f, splat<F>(1.0f / 6));
  exp_f = vfma<W>(exp_f, f, splat<F>(0.5f));
  exp_f = vfma<W>(exp_f, f, splat<F>(1.0f));
  exp_f = vfma<W>(exp_f, f, splat<F>(1.0f));
  const F scale = F((n + 127) << 23);
  return x > 0 ? exp_f * scale : F{};
}

}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
