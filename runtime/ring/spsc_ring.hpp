// Bounded lock-free single-producer / single-consumer ring: how camera threads
// hand frames to the graph without a mutex on the hot path.
#pragma once

#include "runtime/core/error.hpp"

#include <atomic>
#include <cstddef>
#include <memory>
#include <new>
#include <optional>
#include <type_traits>
#include <utility>

namespace hullcap {

// Size of the unit the CPU keeps coherent; indices written by different
// threads live on different lines so they do not ping-pong.
inline constexpr std::size_t kCacheLine = 64;

// A fixed-capacity FIFO for exactly one producer thread and one consumer
// thread at a time (the roles may move between threads only through a
// happens-before edge, e.g. a mutex, a join or an acquire/release pair).
//
// Contract:
//  * capacity is a power of two >= 2, fixed at construction.
//  * try_push / emplace only from the producer, try_pop only from the consumer;
//    neither blocks, allocates or takes a lock.
//  * T may be move-only; it needs no default constructor. Elements left in the
//    ring are destroyed with it.
//  * size_approx() is exact when called by either side while the other is idle,
//    otherwise a snapshot that may be stale by the other side's operations.
template <typename T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity)
      : mask_(capacity - 1), slots_(std::make_unique<Slot[]>(capacity)) {
    HULLCAP_CHECK(capacity >= 2 && (capacity & (capacity - 1)) == 0,
                  "SpscRing capacity must be a power of two >= 2, got {}", capacity);
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  ~SpscRing() {
    while (front() != nullptr) pop_front();
  }

  [[nodiscard]] std::size_t capacity() const { return mask_ + 1; }

  // Producer: appends `value` if there is room. Returns false (and leaves
  // `value` untouched) when the ring is full.
  bool try_push(T&& value) { return emplace(std::move(value)); }
  bool try_push(const T& value) { return emplace(value); }

  // Producer: constructs an element in place; false when full.
  template <typename... Args>
  bool emplace(Args&&... args) {
    const std::size_t tail = producer_.tail.load(std::memory_order_relaxed);
    if (tail - producer_.cached_head == capacity()) {
      producer_.cached_head = consumer_.head.load(std::memory_order_acquire);
      if (tail - producer_.cached_head == capacity()) return false;
    }
    ::new (static_cast<void*>(slots_[tail & mask_].bytes)) T(std::forward<Args>(args)...);
    producer_.tail.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer: moves the oldest element into `out`; false when empty.
  bool try_pop(T& out) {
    T* slot = front();
    if (slot == nullptr) return false;
    out = std::move(*slot);
    pop_front();
    return true;
  }

  // Consumer: the oldest element, or nothing when empty.
  std::optional<T> try_pop() {
    T* slot = front();
    if (slot == nullptr) return std::nullopt;
    std::optional<T> out(std::move(*slot));
    pop_front();
    return out;
  }

  [[nodiscard]] std::size_t size_approx() const {
    const std::size_t head = consumer_.head.load(std::memory_order_acquire);
    const std::size_t tail = producer_.tail.load(std::memory_order_acquire);
    return tail >= head ? tail - head : 0;
  }
  [[nodiscard]] bool empty_approx() const { return size_approx() == 0; }

 private:
  struct Slot {
    alignas(T) unsigned char bytes[sizeof(T)];
  };

  // Consumer: pointer to the oldest element or nullptr when empty.
  T* front() {
    const std::size_t head = consumer_.head.load(std::memory_order_relaxed);
    if (head == consumer_.cached_tail) {
      consumer_.cached_tail = producer_.tail.load(std::memory_order_acquire);
      if (head == consumer_.cached_tail) return nullptr;
    }
    return std::launder(reinterpret_cast<T*>(slots_[head & mask_].bytes));
  }
  void pop_front() {
    const std::size_t head = consumer_.head.load(std::memory_order_relaxed);
    std::launder(reinterpret_cast<T*>(slots_[head & mask_].bytes))->~T();
    consumer_.head.store(head + 1, std::memory_order_release);
  }

  // Indices count up forever (64-bit: no wrap in practice); slot = index & mask.
  struct alignas(kCacheLine) Consumer {
    std::atomic<std::size_t> head{0};
    std::size_t cached_tail = 0;  // consumer's last view of tail
  };
  struct alignas(kCacheLine) Producer {
    std::atomic<std::size_t> tail{0};
    std::size_t cached_head = 0;  // producer's last view of head
  };

  Consumer consumer_;
  Producer producer_;
  alignas(kCacheLine) const std::size_t mask_;
  std::unique_ptr<Slot[]> slots_;
};

}  // namespace hullcap
