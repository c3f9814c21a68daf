// Fixed buffer pools: N equal-size blocks allocated once and handed out as
// reference-counted buffers, so that steady-state frames allocate nothing.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace hullcap {

struct PoolOptions {
  std::size_t block_bytes = 640 * 480 * 3;  // payload size of one block [bytes]
  std::size_t block_count = 32;             // blocks allocated up front [count]
  std::string name = "pool";                // shown in statistics and errors [text]
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

// A snapshot of a pool's counters; each is exact, the set is not atomic.
struct PoolStats {
  std::string name;
  std::size_t block_count = 0;  // blocks owned by the pool [count]
  std::size_t block_bytes = 0;  // payload size of one block [bytes]
  std::uint64_t acquired = 0;   // successful try_acquire() calls [count]
  std::uint64_t released = 0;   // blocks returned by their last handle [count]
  std::uint64_t exhausted = 0;  // try_acquire() calls that found no free block [count]
  std::size_t in_use = 0;       // blocks held by handles now [count]
  std::size_t high_water = 0;   // largest in_use seen [count]
};

namespace detail {
struct PoolCore;
}

// A handle on one pooled block, shared by reference count like std::shared_ptr.
// The block goes back to its pool (lock-free) when the last handle goes, even
// if the pool object itself is already destroyed.
//
// Immutability: a block may be written only while its handle is unique
// (mutable_data() checks this); once copied it is read-only by convention, so
// readers on several threads need no lock.
// Threading: handles may be copied and destroyed concurrently from any thread;
// one handle object is not itself thread-safe (like std::shared_ptr).
class PooledBuffer {
 public:
  PooledBuffer() = default;
  PooledBuffer(const PooledBuffer& other) noexcept;
  PooledBuffer(PooledBuffer&& other) noexcept;
  PooledBuffer& operator=(const PooledBuffer& other) noexcept;
  PooledBuffer& operator=(PooledBuffer&& other) noexcept;
  ~PooledBuffer() { reset(); }

  explicit operator bool() const { return core_ != nullptr; }
  [[nodiscard]] const std::byte* data() const;
  [[nodiscard]] std::size_t size() const;
  // Writable payload; throws ContractError unless this handle is the only one.
  [[nodiscard]] std::byte* mutable_data();
  [[nodiscard]] std::uint32_t use_count() const;
  // Drops this handle's reference (returns the block if it was the last).
  void reset() noexcept;

  // A cv::Mat header over the block, no copy and no reference count: it is
  // valid while some handle on this block lives. rows*cols*elemSize must fit.
  // view() is for reading only; mutable_view() has the same uniqueness check
  // as mutable_data().
  [[nodiscard]] cv::Mat view(int rows, int cols, int type) const;
  [[nodiscard]] cv::Mat mutable_view(int rows, int cols, int type);

 private:
  friend class BufferPool;
  PooledBuffer(detail::PoolCore* core, std::uint32_t index) : core_(core), index_(index) {}
  detail::PoolCore* core_ = nullptr;
  std::uint32_t index_ = 0;
};

// Owner of the blocks. try_acquire() never allocates and never blocks.
// Threading: every member is safe to call concurrently from any thread.
class BufferPool {
 public:
  explicit BufferPool(const PoolOptions& options);
  BufferPool(const BufferPool&) = delete;
  BufferPool& operator=(const BufferPool&) = delete;
  ~BufferPool();

  // A unique handle on a free block, or an empty handle when every block is
  // held (the miss is counted in stats().exhausted).
  [[nodiscard]] PooledBuffer try_acquire();
  [[nodiscard]] PoolStats stats() const;
  [[nodiscard]] std::size_t block_bytes() const;
  [[nodiscard]] std::size_t block_count() const;

 private:
  detail::PoolCore* core_;
};

}  // namespace hullcap
