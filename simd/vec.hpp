// Vector types of one width, for the kernels of one instruction set.
//
// Included only by a kernels_<isa>.cpp file, after it defines
// TETCAST_ISA_NAMESPACE: every function here lives in that namespace, so
// the copies compiled with different -m flags never merge at link time.
// The types are GCC vector extensions (plain arithmetic and compares map
// to the instruction set the file is compiled for); intrinsics appear only
// where the extensions have no operation: gathers, mask bits, permutes.
#include <immintrin.h>

#include <cstdint>

namespace tetcast::simd::TETCAST_ISA_NAMESPACE {

template <int W>
struct Pack {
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

// One bit per lane of a mask.
template <int W>
inline uint32_t mask_bits(typename Pack<W>::I m) {
  if constexpr (W == 16) return _mm512_movepi32_mask(__m512i(m));
  else if constexpr (W == 8) return uint32_t(_mm256_movemask_ps(__m256(m)));
  else return uint32_t(_mm_movemask_ps(__m128(m)));
}

// base[idx[k]] for every lane (SSE4 has no gather instruction). The
// masked forms with a zero source break the dependency on the old
// register contents (and GCC 12's uninitialised-value warning).
template <int W>
inline typename Pack<W>::F gather(const float* base, typename Pack<W>::I idx) {
  if constexpr (W == 16)
    return typename Pack<W>::F(_mm512_mask_i32gather_ps(_mm512_setzero_ps(), 0xFFFF, __m512i(idx), base, 4));
  else if constexpr (W == 8)
    return typename Pack<W>::F(_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, __m256i(idx),
                                                        _mm256_castsi256_ps(_mm256_set1_epi32(-1)), 4));
  else return typename Pack<W>::F{base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]};
}

template <int W>
inline typename Pack<W>::I gather(const uint32_t* base, typename Pack<W>::I idx) {
  const int* b = reinterpret_cast<const int*>(base);
  if constexpr (W == 16)
    return typename Pack<W>::I(_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), 0xFFFF, __m512i(idx), b, 4));
  else if constexpr (W == 8)
    return typename Pack<W>::I(_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), b, __m256i(idx),
                                                           _mm256_set1_epi32(-1), 4));
  else return typename Pack<W>::I{b[idx[0]], b[idx[1]], b[idx[2]], b[idx[3]]};
}

// A small table (n entries) read per lane: from a register by a permute
// where it fits one vector, else by a gather.
template <int W>
struct SmallTable {
  typename Pack<W>::F reg{};
  const float* data = nullptr;
  bool in_register = false;

  SmallTable() = default;
  SmallTable(const float* table, int n) : data(table), in_register(n <= W && W >= 8) {
    if (in_register)
      for (int k = 0; k < n; ++k) reg[k] = table[k];
  }
  typename Pack<W>::F operator[](typename Pack<W>::I idx) const {
    if constexpr (W == 16) {
      if (in_register) return typename Pack<W>::F(_mm512_maskz_permutexvar_ps(0xFFFF, __m512i(idx), __m512(reg)));
    } else if constexpr (W == 8) {
      if (in_register) return typename Pack<W>::F(_mm256_permutevar8x32_ps(__m256(reg), __m256i(idx)));
    }
    return gather<W>(data, idx);
  }
};

template <int W>
inline typename Pack<W>::F vsqrt(typename Pack<W>::F x) {
  if constexpr (W == 16) return typename Pack<W>::F(_mm512_maskz_sqrt_ps(0xFFFF, __m512(x)));
  else if constexpr (W == 8) return typename Pack<W>::F(_mm256_sqrt_ps(__m256(x)));
  else return typename Pack<W>::F(_mm_sqrt_ps(__m128(x)));
}

template <class V>
inline V vmin(V a, V b) {
  return a < b ? a : b;
}
template <class V>
inline V vmax(V a, V b) {
  return a > b ? a : b;
}

}  // namespace tetcast::simd::TETCAST_ISA_NAMESPACE
