// Lock-free block pool: a Treiber stack of free block indices with an ABA tag.
#include "runtime/pool/buffer_pool.hpp"

#include "runtime/core/error.hpp"

#include <algorithm>
#include <atomic>
#include <memory>
#include <new>

namespace hullcap {

void PoolOptions::check() const {
  if (block_bytes == 0) throw Error(fmt::format("pool '{}': block_bytes must be > 0", name));
  if (block_count == 0 || block_count >= 0xffffffffu)
    throw Error(
        fmt::format("pool '{}': block_count must be in [1, 2^32-1), got {}", name, block_count));
}

namespace detail {

namespace {
constexpr std::size_t kAlign = 64;
constexpr std::uint32_t kNone = 0xffffffffu;
}  // namespace

struct alignas(kAlign) BlockHeader {
  std::atomic<std::uint32_t> refs{0};
  // Next free block; atomic because a popping thread may read it while the
  // block is being pushed again (the tag then makes that pop fail).
  std::atomic<std::uint32_t> next{kNone};
};

struct PoolCore {
  explicit PoolCore(const PoolOptions& options)
      : name(options.name),
        block_bytes(options.block_bytes),
        stride((options.block_bytes + kAlign - 1) / kAlign * kAlign),
        block_count(options.block_count),
        headers(std::make_unique<BlockHeader[]>(options.block_count)),
        memory(static_cast<std::byte*>(
            ::operator new (stride* block_count, std::align_val_t{kAlign}))) {
    for (std::size_t i = 0; i < block_count; ++i)
      headers[i].next.store(i + 1 < block_count ? static_cast<std::uint32_t>(i + 1) : kNone,
                            std::memory_order_relaxed);
    free_head.store(pack(0, 0), std::memory_order_release);
  }
  PoolCore(const PoolCore&) = delete;
  PoolCore& operator=(const PoolCore&) = delete;
  ~PoolCore() { ::operator delete (memory, std::align_val_t{kAlign}); }

  static std::uint64_t pack(std::uint32_t tag, std::uint32_t index) {
    return (static_cast<std::uint64_t>(tag) << 32) | index;
  }
  static std::uint32_t index_of(std::uint64_t v) { return static_cast<std::uint32_t>(v); }
  static std::uint32_t tag_of(std::uint64_t v) { return static_cast<std::uint32_t>(v >> 32); }

  std::uint32_t pop_free() {
    std::uint64_t head = free_head.load(std::memory_order_acquire);
    for (;;) {
      const std::uint32_t index = index_of(head);
      if (index == kNone) return kNone;
      const std::uint32_t next = headers[index].next.load(std::memory_order_relaxed);
      if (free_head.compare_exchange_weak(head, pack(tag_of(head) + 1, next),
                                          std::memory_order_acq_rel, std::memory_order_acquire))
        return index;
    }
  }
  void push_free(std::uint32_t index) {
    std::uint64_t head = free_head.load(std::memory_order_relaxed);
    for (;;) {
      headers[index].next.store(index_of(head), std::memory_order_relaxed);
      if (free_head.compare_exchange_weak(head, pack(tag_of(head) + 1, index),
                                          std::memory_order_release, std::memory_order_relaxed))
        return;
    }
  }
  // One reference for the BufferPool object plus one per held block; the
  // last to go frees the memory, so handles may outlive the pool.
  void unref() {
    if (holders.fetch_sub(1, std::memory_order_acq_rel) == 1) delete this;
  }
  void release_block(std::uint32_t index) {
    released.fetch_add(1, std::memory_order_relaxed);
    push_free(index);
    unref();
  }

  const std::string name;
  const std::size_t block_bytes;
  const std::size_t stride;
  const std::size_t block_count;
  std::unique_ptr<BlockHeader[]> headers;
  std::byte* memory;
  // Index kNone means empty; the upper 32 bits are an ABA tag.
  alignas(kAlign) std::atomic<std::uint64_t> free_head{pack(0, kNone)};
  alignas(kAlign) std::atomic<std::uint32_t> holders{1};
  std::atomic<std::uint64_t> acquired{0};
  std::atomic<std::uint64_t> released{0};
  std::atomic<std::uint64_t> exhausted{0};
  std::atomic<std::size_t> high_water{0};
};

}  // namespace detail

PooledBuffer::PooledBuffer(const PooledBuffer& other) noexcept
    : core_(other.core_), index_(other.index_) {
  if (core_ != nullptr) core_->headers[index_].refs.fetch_add(1, std::memory_order_relaxed);
}

PooledBuffer::PooledBuffer(PooledBuffer&& other) noexcept
    : core_(other.core_), index_(other.index_) {
  other.core_ = nullptr;
}

PooledBuffer& PooledBuffer::operator=(const PooledBuffer& other) noexcept {
  if (this != &other) {
    PooledBuffer copy(other);
    *this = std::move(copy);
  }
  return *this;
}

PooledBuffer& PooledBuffer::operator=(PooledBuffer&& other) noexcept {
  if (this != &other) {
    reset();
    core_ = other.core_;
    index_ = other.index_;
    other.core_ = nullptr;
  }
  return *this;
}

void PooledBuffer::reset() noexcept {
  if (core_ == nullptr) return;
  detail::PoolCore* core = core_;
  core_ = nullptr;
  // acq_rel: the releasing thread's reads of the block happen before the
  // block is handed to its next writer.
  if (core->headers[index_].refs.fetch_sub(1, std::memory_order_acq_rel) == 1)
    core->release_block(index_);
}

const std::byte* PooledBuffer::data() const {
  HULLCAP_CHECK(core_ != nullptr, "data() on an empty PooledBuffer");
  return core_->memory + index_ * core_->stride;
}

std::size_t PooledBuffer::size() const { return core_ == nullptr ? 0 : core_->block_bytes; }

std::byte* PooledBuffer::mutable_data() {
  HULLCAP_CHECK(core_ != nullptr, "mutable_data() on an empty PooledBuffer");
  HULLCAP_CHECK(use_count() == 1, "pool '{}': block {} is shared ({} handles) and so read-only",
                core_->name, index_, use_count());
  return core_->memory + index_ * core_->stride;
}

std::uint32_t PooledBuffer::use_count() const {
  return core_ == nullptr ? 0 : core_->headers[index_].refs.load(std::memory_order_acquire);
}

namespace {
void check_view(std::size_t bytes, int rows, int cols, int type) {
  HULLCAP_CHECK(rows > 0 && cols > 0, "view of {}x{} pixels", cols, rows);
  const std::size_t need =
      static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) * CV_ELEM_SIZE(type);
  HULLCAP_CHECK(need <= bytes, "view of {}x{} type {} needs {} bytes, block has {}", cols, rows,
                type, need, bytes);
}
}  // namespace

cv::Mat PooledBuffer::view(int rows, int cols, int type) const {
  check_view(size(), rows, cols, type);
  // cv::Mat over external data never writes or frees it; const_cast only
  // because cv::Mat has no const element type.
  return cv::Mat(rows, cols, type, const_cast<std::byte*>(data()));
}

cv::Mat PooledBuffer::mutable_view(int rows, int cols, int type) {
  check_view(size(), rows, cols, type);
  return cv::Mat(rows, cols, type, mutable_data());
}

BufferPool::BufferPool(const PoolOptions& options) : core_(nullptr) {
  options.check();
  core_ = new detail::PoolCore(options);
}

BufferPool::~BufferPool() { core_->unref(); }

PooledBuffer BufferPool::try_acquire() {
  const std::uint32_t index = core_->pop_free();
  if (index == detail::kNone) {
    core_->exhausted.fetch_add(1, std::memory_order_relaxed);
    return {};
  }
  core_->holders.fetch_add(1, std::memory_order_relaxed);
  core_->headers[index].refs.store(1, std::memory_order_relaxed);
  const std::uint64_t acquired = core_->acquired.fetch_add(1, std::memory_order_relaxed) + 1;
  const std::uint64_t in_use = acquired - core_->released.load(std::memory_order_relaxed);
  std::size_t seen = core_->high_water.load(std::memory_order_relaxed);
  while (in_use > seen &&
         !core_->high_water.compare_exchange_weak(seen, in_use, std::memory_order_relaxed)) {
  }
  return PooledBuffer(core_, index);
}

PoolStats BufferPool::stats() const {
  PoolStats s;
  s.name = core_->name;
  s.block_count = core_->block_count;
  s.block_bytes = core_->block_bytes;
  s.released = core_->released.load(std::memory_order_acquire);
  s.acquired = core_->acquired.load(std::memory_order_acquire);
  s.exhausted = core_->exhausted.load(std::memory_order_relaxed);
  s.in_use = s.acquired >= s.released ? s.acquired - s.released : 0;
  s.high_water = std::min(core_->high_water.load(std::memory_order_relaxed), s.block_count);
  return s;
}

std::size_t BufferPool::block_bytes() const { return core_->block_bytes; }
std::size_t BufferPool::block_count() const { return core_->block_count; }

}  // namespace hullcap
