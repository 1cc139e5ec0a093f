// SharedArray<T>: an immutable array that either owns its elements (moved in from a
// std::vector) or views memory that an owner it shares keeps alive.
//
// The slab sets and label images of a part dataset live in the memory-mapped dataset file
// (part_dataset.hpp): every image's arrays point into the one read-only mapping, so the
// processes of a batch share a single copy through the page cache. Arrays built in memory (a
// test view's slabs) own their storage the same way. Copies share; nothing mutates.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

namespace partgrasp {

template <typename T>
class SharedArray {
 public:
  using value_type = T;
  using const_iterator = const T*;
  using iterator = const T*;

  SharedArray() = default;
  // Takes the vector's elements (implicit, so that `set.runs = std::move(runs)` reads plainly).
  SharedArray(std::vector<T>&& elements) {  // NOLINT(google-explicit-constructor)
    if (elements.empty()) return;
    auto owned = std::make_shared<const std::vector<T>>(std::move(elements));
    data_ = owned->data();
    size_ = owned->size();
    owner_ = std::move(owned);
  }
  // Views `elements`, which `owner` keeps alive.
  SharedArray(std::span<const T> elements, std::shared_ptr<const void> owner)
      : owner_(std::move(owner)), data_(elements.data()), size_(elements.size()) {}

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const T* data() const { return data_; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  const T& front() const { return data_[0]; }
  const T& back() const { return data_[size_ - 1]; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  std::span<const T> span() const { return {data_, size_}; }
  operator std::span<const T>() const { return span(); }  // NOLINT(google-explicit-constructor)

  friend bool operator==(const SharedArray& a, const SharedArray& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end());
  }

 private:
  std::shared_ptr<const void> owner_;
  const T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace partgrasp
