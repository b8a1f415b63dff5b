#pragma once
// Large arrays on transparent huge pages. On a machine whose kernel backs
// memory with huge pages only on request (transparent_hugepage=madvise, the
// common default), filling a fresh array of hundreds of MiB costs more in
// 4 KiB page faults than in the writes; asking for huge pages first makes
// the faults 512 times fewer. Small arrays are left alone. Public, for an
// embedder filling a CellMesh's arrays of a large mesh itself (as the
// Python module does).
#include <sys/mman.h>

#include <cstdint>
#include <vector>

namespace tetcast::memory {

inline constexpr size_t kHugePage = size_t(2) << 20;

// Reserves room for n elements and asks for huge pages over it; the
// caller then resizes (or fills) as usual.
template <class T, class A>
void reserve_huge(std::vector<T, A>& v, size_t n) {
  v.reserve(n);
  const size_t bytes = n * sizeof(T);
  if (bytes < 4 * kHugePage) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(v.data()) + kHugePage - 1) & ~(kHugePage - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(v.data()) + bytes) & ~(kHugePage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice only
}

template <class T, class A>
void resize_huge(std::vector<T, A>& v, size_t n) {
  reserve_huge(v, n);
  v.resize(n);
}

// v holds n copies of value, on huge pages.
template <class T, class A>
void assign_huge(std::vector<T, A>& v, size_t n, const T& value) {
  reserve_huge(v, n);
  v.assign(n, value);
}

// A copy of [first, last) on huge pages.
template <class T, class It>
std::vector<T> copy_huge(It first, It last) {
  std::vector<T> v;
  reserve_huge(v, size_t(last - first));
  v.assign(first, last);
  return v;
}

}  // namespace tetcast::memory
