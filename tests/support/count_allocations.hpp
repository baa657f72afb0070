// Counts heap allocations for no-allocation tests. Include from exactly one
// translation unit of a test binary (it replaces the global operator new and
// delete): set g_count_allocs, run the code, read g_allocs.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace coadm::test_support {
inline std::atomic<bool> g_count_allocs{false};
inline std::atomic<long> g_allocs{0};
}  // namespace coadm::test_support

void* operator new(size_t n) {
  if (coadm::test_support::g_count_allocs.load(std::memory_order_relaxed)) coadm::test_support::g_allocs.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// g++ 12 flags free() on memory from the replaced operator new once both are
// inlined into allocator calls; here they are the matching pair by construction.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
