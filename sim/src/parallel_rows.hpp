#pragma once
// Splits image rows over the machine's cores for per-pixel loops. One pool of workers per process that
// sleep on a condition variable between loops (unlike OpenMP's spinning workers they leave the cores to
// the OSMesa rasteriser). Rows are handed out in small chunks from a shared counter, so a band with
// more surface does not hold the others up and a worker that wakes late takes less. Results never
// depend on the split (every pixel's randomness is keyed by the pixel); the row function must not throw.
#include <type_traits>

namespace twinrig::sim {
namespace detail {
/// Runs rows(begin, end) over [0, rows) in chunks on the pool and the calling thread; serially when
/// the pool is already running a loop (a nested or concurrent call) or the machine has one core.
void run_row_chunks(int rows, void (*chunk)(void* context, int begin, int end), void* context);
}  // namespace detail

template <typename RowFunction>
void parallel_rows(int rows, RowFunction&& fn) {
  using F = std::remove_reference_t<RowFunction>;
  detail::run_row_chunks(
      rows,
      [](void* context, int begin, int end) {
        F& f = *static_cast<F*>(context);
        for (int r = begin; r < end; ++r) f(r);
      },
      const_cast<void*>(static_cast<const void*>(&fn)));
}

}  // namespace twinrig::sim
