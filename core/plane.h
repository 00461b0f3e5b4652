// Plane<T>: one channel of an image, planar, rows 64-byte aligned and padded.
//
// Layout: `rowStride()` elements per row (a multiple of 64 bytes, and at least width rounded up to
// 16 elements), `paddedHeight()` rows (height rounded up to a multiple of 8), so kernels that walk
// 16x4 or 8x8 pixel blocks never need remainder loops: reads and writes of the padding are in
// bounds. Padding holds zeros (or whatever a kernel last wrote there) and is never part of an
// image's content.
// Move-only; copy explicitly with CopyTo. Not thread-safe for concurrent writes to the same row
// range; disjoint row or tile ranges may be written from different threads.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

#include <sys/mman.h>

#include "core/check.h"

namespace gloam {

constexpr int kPlaneAlignBytes = 64;
constexpr int kPlaneRowPadElements = 16;
constexpr int kPlaneHeightPad = 8;
constexpr size_t kHugePageBytes = size_t(2) << 20;

template <typename T>
class Plane {
 public:
  Plane() = default;
  Plane(int width, int height) { Allocate(width, height); }
  Plane(const Plane&) = delete;
  Plane& operator=(const Plane&) = delete;
  Plane(Plane&& o) noexcept { *this = std::move(o); }
  Plane& operator=(Plane&& o) noexcept {
    if (this != &o) {
      Free();
      data_ = std::exchange(o.data_, nullptr);
      width_ = std::exchange(o.width_, 0);
      height_ = std::exchange(o.height_, 0);
      stride_ = std::exchange(o.stride_, 0);
      paddedHeight_ = std::exchange(o.paddedHeight_, 0);
    }
    return *this;
  }
  ~Plane() { Free(); }

  void Allocate(int width, int height) {
    GLOAM_CHECK(width >= 0 && height >= 0);
    Free();
    width_ = width;
    height_ = height;
    constexpr int kAlignElems = kPlaneAlignBytes / sizeof(T) > kPlaneRowPadElements
                                    ? int(kPlaneAlignBytes / sizeof(T))
                                    : kPlaneRowPadElements;
    stride_ = (width + kAlignElems - 1) / kAlignElems * kAlignElems;
    paddedHeight_ = (height + kPlaneHeightPad - 1) / kPlaneHeightPad * kPlaneHeightPad;
    size_t bytes = sizeBytes();
    if (bytes == 0) return;
    // Planes of 2 MB or more go on transparent huge pages where the kernel allows it: a 720p
    // G-buffer is 45 MB, and faulting it in 4 KB pages took ~120 ms in this project's VMs.
    const bool huge = bytes >= kHugePageBytes;
    const size_t alignment = huge ? kHugePageBytes : size_t(kPlaneAlignBytes);
    const size_t allocBytes = (bytes + alignment - 1) / alignment * alignment;
    data_ = static_cast<T*>(std::aligned_alloc(alignment, allocBytes));
    if (!data_) throw std::bad_alloc();
    if (huge) madvise(data_, allocBytes, MADV_HUGEPAGE);  // a hint: failure just means 4 KB pages
    std::memset(static_cast<void*>(data_), 0, bytes);
  }

  void Fill(T value) {
    size_t n = size_t(stride_) * paddedHeight_;
    for (size_t i = 0; i < n; ++i) data_[i] = value;
  }
  void CopyTo(Plane& dst) const {
    dst.Allocate(width_, height_);
    if (sizeBytes()) std::memcpy(static_cast<void*>(dst.data_), data_, sizeBytes());
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int rowStride() const { return stride_; }
  int paddedHeight() const { return paddedHeight_; }
  size_t sizeBytes() const { return size_t(stride_) * paddedHeight_ * sizeof(T); }
  T* row(int y) { return data_ + size_t(y) * stride_; }
  const T* row(int y) const { return data_ + size_t(y) * stride_; }
  T& at(int x, int y) { return data_[size_t(y) * stride_ + x]; }
  const T& at(int x, int y) const { return data_[size_t(y) * stride_ + x]; }
  T* data() { return data_; }
  const T* data() const { return data_; }

 private:
  void Free() {
    std::free(data_);
    data_ = nullptr;
  }
  T* data_ = nullptr;
  int width_ = 0, height_ = 0, stride_ = 0, paddedHeight_ = 0;
};

}  // namespace gloam
