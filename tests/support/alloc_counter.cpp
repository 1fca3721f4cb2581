// The allocation counter: global operator new and, outside sanitizer builds, the C allocator
// itself (malloc, calloc, realloc, aligned allocations) are replaced in the test binary, so
// allocations made by libraries (Cyclone DDS, OpenCV, libstdc++) are counted too. Sanitizers
// own the C allocator: there only operator new is counted (thread_allocation_sees_malloc()).
#include "alloc_counter.hpp"

#include <execinfo.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "alloc_guard.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define APACE_COUNT_MALLOC 0
#else
#define APACE_COUNT_MALLOC 1
#endif

namespace {
// initial-exec: no lazy TLS set-up (which could itself allocate) inside malloc.
__attribute__((tls_model("initial-exec"))) thread_local std::size_t g_allocations = 0;
__attribute__((tls_model("initial-exec"))) thread_local apace::testing::detail::GuardFrame g_guard;

// An allocation beyond an armed guard's limit: the stack of the allocating call, then abort.
[[noreturn]] void guard_failed() noexcept {
  g_guard.armed = false;
  char head[160];
  const int n = std::snprintf(head, sizeof(head),
                              "AllocationGuard: allocation in a guarded scope (%zu allocations, limit %zu) at:\n",
                              g_allocations - g_guard.start, g_guard.limit);
  if (n > 0) (void)!::write(STDERR_FILENO, head, static_cast<std::size_t>(n));
  void* frames[64];
  const int depth = ::backtrace(frames, 64);
  ::backtrace_symbols_fd(frames, depth, STDERR_FILENO);
  std::abort();
}

inline void note_allocation() noexcept {
  ++g_allocations;
  if (g_guard.armed && g_allocations - g_guard.start > g_guard.limit) guard_failed();
}
}  // namespace

#if APACE_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  note_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  note_allocation();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  note_allocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  note_allocation();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr && n != 0) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}  // extern "C"
#endif

namespace {
// With the C allocator counted, operator new is counted once, by malloc.
void* counted_alloc(std::size_t n) {
  if (!APACE_COUNT_MALLOC) note_allocation();
  if (n == 0) n = 1;
  if (void* p = std::malloc(n)) return p;
  throw std::bad_alloc();
}

void* counted_aligned_alloc(std::size_t n, std::align_val_t al) {
  if (!APACE_COUNT_MALLOC) note_allocation();
  const auto a = static_cast<std::size_t>(al);
  const std::size_t rounded = (n + a - 1) / a * a;
  if (void* p = std::aligned_alloc(a, rounded == 0 ? a : rounded)) return p;
  throw std::bad_alloc();
}

// The nothrow forms (std::stable_sort's temporary buffer uses them): replaced too, or a
// sanitizer's own operator new would hand out what our operator delete frees with free().
void* counted_alloc_nothrow(std::size_t n) noexcept {
  if (!APACE_COUNT_MALLOC) note_allocation();
  return std::malloc(n == 0 ? 1 : n);
}
void* counted_aligned_alloc_nothrow(std::size_t n, std::align_val_t al) noexcept {
  if (!APACE_COUNT_MALLOC) note_allocation();
  const auto a = static_cast<std::size_t>(al);
  const std::size_t rounded = (n + a - 1) / a * a;
  return std::aligned_alloc(a, rounded == 0 ? a : rounded);
}
}  // namespace

namespace apace::testing {
std::size_t thread_allocation_count() noexcept { return g_allocations; }

namespace detail {
GuardFrame arm_guard(std::size_t limit) noexcept {
  // backtrace() loads the unwinder (and allocates) on its first call: never inside a guard.
  static const bool warmed = [] {
    void* frame[2];
    return ::backtrace(frame, 2) >= 0;
  }();
  (void)warmed;
  const GuardFrame previous = g_guard;
  if (previous.armed) {  // never looser than the enclosing guard's remaining allowance
    const std::size_t used = g_allocations - previous.start;
    limit = std::min(limit, used >= previous.limit ? std::size_t{0} : previous.limit - used);
  }
  g_guard = GuardFrame{true, g_allocations, limit};
  return previous;
}
void restore_guard(const GuardFrame& previous) noexcept { g_guard = previous; }
GuardFrame suspend_guard() noexcept {
  GuardFrame suspended = g_guard;
  suspended.start = g_allocations - suspended.start;  // what it had used, while suspended
  g_guard.armed = false;
  return suspended;
}
void resume_guard(GuardFrame suspended) noexcept {
  suspended.start = g_allocations - suspended.start;  // the same use from here on
  g_guard = suspended;
}
}  // namespace detail

bool thread_allocation_sees_malloc() noexcept { return APACE_COUNT_MALLOC != 0; }
}  // namespace apace::testing

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned_alloc(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned_alloc(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc_nothrow(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc_nothrow(n); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return counted_aligned_alloc_nothrow(n, a); }
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return counted_aligned_alloc_nothrow(n, a); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
