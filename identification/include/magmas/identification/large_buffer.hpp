#pragma once
/// \file large_buffer.hpp
/// advise_huge_pages: asks the kernel (Linux, transparent huge pages in `madvise` mode) to
/// back a large buffer by 2 MiB pages. Why: a long record's arrays (a 10 min, 10 kHz record:
/// ~50 MB per column) are first touched page by page; with 4 KiB pages that is ~12000 page
/// faults per array, which on a virtual machine cost more than the FFT itself (measured: a
/// quarter of `magmas identify`'s CPU time). Call it after allocating, before writing. A no-op
/// for buffers under 4 MiB, elsewhere than Linux, or when the kernel declines.
#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace magmas::identification {

inline void advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  if (data == nullptr || bytes < 2 * kHuge) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = (begin + bytes) & ~(kHuge - 1);
  if (last > first) (void)madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace magmas::identification
