#pragma once
// Counting global operator new for the zero-allocation tests (docs/conventions.md: after warm-up, a
// frame of the same size allocates nothing).
//
// Include this header in exactly ONE translation unit of a test executable with
// LIDARLOC_DEFINE_ALLOCATION_COUNTER defined first: that TU then replaces the global
// operator new/delete (forwarding to malloc/free). The WHOLE family is replaced — plain, array,
// nothrow, aligned, sized — so that every allocation pairs with a matching deallocation: leaving
// one form (e.g. nothrow new, which std::stable_sort uses) to the runtime makes AddressSanitizer
// report alloc-dealloc-mismatch when our delete frees it. Every other TU includes it plainly and calls
// lidarloc::test::count_allocations(fn), which returns how many allocations fn() made.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace lidarloc::test {

inline std::atomic<bool>& allocation_counting() {
  static std::atomic<bool> on{false};
  return on;
}
inline std::atomic<std::size_t>& allocation_count() {
  static std::atomic<std::size_t> n{0};
  return n;
}

inline std::atomic<std::size_t>& largest_allocation() {
  static std::atomic<std::size_t> n{0};
  return n;
}

/// RAII counting scope: counts the allocations (and the largest request, in bytes) made while it
/// lives. Keep Catch2 assertions outside the scope: they allocate.
class AllocationScope {
 public:
  AllocationScope() {
    allocation_count() = 0;
    largest_allocation() = 0;
    allocation_counting() = true;
  }
  ~AllocationScope() { allocation_counting() = false; }
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  std::size_t allocations() const { return allocation_count().load(); }
  std::size_t largest() const { return largest_allocation().load(); }
};

/// Number of heap allocations made while fn() runs (on this or any thread).
template <typename Fn>
std::size_t count_allocations(Fn&& fn) {
  AllocationScope scope;
  fn();
  return scope.allocations();
}

}  // namespace lidarloc::test

#ifdef LIDARLOC_DEFINE_ALLOCATION_COUNTER
namespace lidarloc::test::detail {
inline void* counted_alloc_nothrow(std::size_t n, std::size_t align = 0) noexcept {
  if (allocation_counting().load(std::memory_order_relaxed)) {
    allocation_count().fetch_add(1, std::memory_order_relaxed);
    std::size_t seen = largest_allocation().load(std::memory_order_relaxed);
    while (n > seen && !largest_allocation().compare_exchange_weak(seen, n, std::memory_order_relaxed)) {
    }
  }
  void* p = nullptr;
  if (align > alignof(std::max_align_t)) {
    const std::size_t a = align < sizeof(void*) ? sizeof(void*) : align;
    p = std::aligned_alloc(a, (n + a - 1) / a * a);
  } else {
    p = std::malloc(n == 0 ? 1 : n);
  }
  return p;
}
inline void* counted_alloc(std::size_t n, std::size_t align = 0) {
  if (void* p = counted_alloc_nothrow(n, align)) return p;
  throw std::bad_alloc();
}
}  // namespace lidarloc::test::detail

void* operator new(std::size_t n) { return lidarloc::test::detail::counted_alloc(n); }
void* operator new[](std::size_t n) { return lidarloc::test::detail::counted_alloc(n); }
void* operator new(std::size_t n, std::align_val_t a) { return lidarloc::test::detail::counted_alloc(n, std::size_t(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return lidarloc::test::detail::counted_alloc(n, std::size_t(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return lidarloc::test::detail::counted_alloc_nothrow(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return lidarloc::test::detail::counted_alloc_nothrow(n); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return lidarloc::test::detail::counted_alloc_nothrow(n, std::size_t(a));
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return lidarloc::test::detail::counted_alloc_nothrow(n, std::size_t(a));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#endif
