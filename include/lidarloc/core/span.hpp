#pragma once
/// @file
/// Span — a C++17 stand-in for std::span: a non-owning (pointer, size) pair. Algorithms take
/// `Span<const std::uint32_t>` for "these points of the view" so a subset is passed without a copy.
/// Heap: none; the data must outlive the span. Thread safety: a value type.

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "lidarloc/core/assert.hpp"

namespace lidarloc {

template <typename T>
class Span {
 public:
  constexpr Span() = default;
  constexpr Span(T* data, std::size_t size) : data_(data), size_(size) {}
  template <typename U, typename A,
            typename = std::enable_if_t<std::is_convertible_v<U (*)[], T (*)[]>>>
  Span(std::vector<U, A>& v) : data_(v.data()), size_(v.size()) {}  // NOLINT: implicit like std::span
  template <typename U, typename A,
            typename = std::enable_if_t<std::is_convertible_v<const U (*)[], T (*)[]>>>
  Span(const std::vector<U, A>& v) : data_(v.data()), size_(v.size()) {}  // NOLINT
  template <std::size_t N>
  constexpr Span(T (&a)[N]) : data_(a), size_(N) {}  // NOLINT

  constexpr T* data() const { return data_; }
  constexpr std::size_t size() const { return size_; }
  constexpr bool empty() const { return size_ == 0; }
  constexpr T* begin() const { return data_; }
  constexpr T* end() const { return data_ + size_; }
  T& operator[](std::size_t i) const {
    LIDARLOC_ASSERT(i < size_, "Span index out of range");
    return data_[i];
  }
  Span subspan(std::size_t first, std::size_t n) const {
    LIDARLOC_ASSERT(first + n <= size_, "subspan out of range");
    return {data_ + first, n};
  }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

/// Indices of points in a view.
using IndexSpan = Span<const std::uint32_t>;

}  // namespace lidarloc
