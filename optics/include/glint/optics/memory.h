#pragma once
// Memory advice for large arrays touched once.
#include <cstddef>
#include <cstdint>

#include <sys/mman.h>

namespace glint {

// Asks for transparent huge pages for the 2 MB-aligned part of [p, p + bytes): a large array
// filled once then costs a few page faults instead of one per 4 KB page (a first touch of
// fresh memory is the dearest thing a large array does on a virtual machine). Advice only:
// nothing changes, and nothing fails, where the kernel does not follow it.
inline void adviseHugePages(const void* p, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const std::uintptr_t at = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t lo = (at + kHuge - 1) & ~(kHuge - 1), hi = (at + bytes) & ~(kHuge - 1);
#ifdef MADV_HUGEPAGE
  if (p && hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
  (void)lo, (void)hi;
#endif
}

// The same for the room a vector has reserved (its capacity).
template <class Vector>
void adviseHugePages(const Vector& v) {
  adviseHugePages(v.data(), v.capacity() * sizeof(typename Vector::value_type));
}

}  // namespace glint
