// Allocation of large tables.
//
// DefaultInitVector<T>: a std::vector whose resize() default-initialises instead of
// value-initialising, so for trivially constructible element types (integers, std::array of
// them) the new elements are left unwritten: a large table that is filled completely afterwards
// (e.g. in parallel blocks, each block first touching its own pages) is not zeroed by one
// thread first. Its allocator also asks Linux for transparent huge pages (madvise
// MADV_HUGEPAGE) for blocks of kHugePageMinBytes and more: on this project's machines a 4 KiB
// page fault costs about 20 us (about 5 s per GB first touched), a 2 MiB one far less per byte.
// The contents and every other operation are std::vector's.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace sfcarve {

inline constexpr size_t kHugePageBytes = size_t(2) << 20;    // x86-64 transparent huge page
inline constexpr size_t kHugePageMinBytes = size_t(4) << 20;  // smaller blocks: plain new

template <typename T>
struct DefaultInitAllocator {
  using value_type = T;
  template <typename U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <typename U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}

  T* allocate(size_t n) {
    if (n > size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    const size_t bytes = n * sizeof(T);
    if (bytes < kHugePageMinBytes) return static_cast<T*>(::operator new(bytes));
    const size_t rounded = (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
    void* p = std::aligned_alloc(kHugePageBytes, rounded);
    if (!p) throw std::bad_alloc();
#if defined(__linux__)
    madvise(p, rounded, MADV_HUGEPAGE);  // a hint: failure only means small pages
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) noexcept {
    if (n * sizeof(T) < kHugePageMinBytes)
      ::operator delete(p);
    else
      std::free(p);
  }

  // No arguments: default-initialise (no write for trivial types).
  template <typename U>
  void construct(U* p) noexcept(noexcept(::new (static_cast<void*>(p)) U)) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }

  template <typename U>
  bool operator==(const DefaultInitAllocator<U>&) const noexcept {
    return true;
  }
  template <typename U>
  bool operator!=(const DefaultInitAllocator<U>&) const noexcept {
    return false;
  }
};

// Elements added by resize(n) are uninitialised for trivial T; every other operation is
// std::vector's.
template <typename T>
using DefaultInitVector = std::vector<T, DefaultInitAllocator<T>>;

// A fixed-size table of T whose elements the caller constructs (placement new, see set()),
// e.g. in parallel blocks: unlike a std::vector's resize(), no thread writes the whole table
// first, for element types whose default constructor writes (Moments: zeros). T must be
// trivially destructible (elements are never destroyed, only overwritten). Storage as
// DefaultInitAllocator (huge pages for large tables).
template <typename T>
class FirstTouchArray {
  static_assert(std::is_trivially_destructible<T>::value, "FirstTouchArray: T is not trivially destructible");

 public:
  FirstTouchArray() = default;
  FirstTouchArray(const FirstTouchArray&) = delete;
  FirstTouchArray& operator=(const FirstTouchArray&) = delete;
  ~FirstTouchArray() { release(); }

  // Storage for n elements, none of them constructed yet; a no-op when the size is n already
  // (the elements stay).
  void allocate(size_t n) {
    if (n == n_) return;
    release();
    if (n > 0) p_ = DefaultInitAllocator<T>().allocate(n);
    n_ = n;
  }
  // Constructs element i as a copy of v (over whatever was there).
  void set(size_t i, const T& v) { ::new (static_cast<void*>(p_ + i)) T(v); }

  size_t size() const { return n_; }
  T& operator[](size_t i) { return p_[i]; }
  const T& operator[](size_t i) const { return p_[i]; }
  const T* begin() const { return p_; }
  const T* end() const { return p_ + n_; }

 private:
  void release() {
    if (p_) DefaultInitAllocator<T>().deallocate(p_, n_);
    p_ = nullptr;
    n_ = 0;
  }
  T* p_ = nullptr;
  size_t n_ = 0;
};

}  // namespace sfcarve
