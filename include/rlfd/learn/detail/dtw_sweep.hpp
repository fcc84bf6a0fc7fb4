#pragma once
/// \file
/// Internals of learn/dtw.hpp: the anti-diagonal sweep of the DTW accumulated-cost recursion.
///
/// Cell (i, j) lies on anti-diagonal k = i + j. Cells of one anti-diagonal depend only on the two
/// previous anti-diagonals, so the inner loop has no loop-carried dependency and vectorises. Each
/// anti-diagonal is stored by i relative to base(k) = max(0, k - M + 1) with one slot of padding on
/// each side, so a buffer holds min(N, M) + 2 values: O(min(N, M)) memory for the cost-only form.
/// Cells outside the matrix or the band read +inf sentinels written next to each computed range.

#include "rlfd/core/detail/simd.hpp"
#include "rlfd/learn/detail/dtw_math.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

namespace rlfd {
namespace detail {

/// True when `Cost` offers the strip form fill_antidiagonal(i_begin, k, count, out).
template <typename Cost, typename Scalar, typename = void>
struct HasFillAntidiagonal : std::false_type {};
template <typename Cost, typename Scalar>
struct HasFillAntidiagonal<Cost, Scalar,
                           std::void_t<decltype(std::declval<const Cost&>().fill_antidiagonal(
                               Eigen::Index{}, Eigen::Index{}, Eigen::Index{}, std::declval<Scalar*>()))>>
    : std::true_type {};

/// Fills out[t] = cost(i_begin + t, k - i_begin - t) for t < count, with the strip form when the
/// cost has one and cell by cell otherwise.
template <typename Scalar, typename Cost>
void fill_cost_strip(const Cost& cost, Eigen::Index i_begin, Eigen::Index k, Eigen::Index count, Scalar* out) {
  if constexpr (HasFillAntidiagonal<Cost, Scalar>::value) {
    cost.fill_antidiagonal(i_begin, k, count, out);
  } else {
    for (Eigen::Index t = 0; t < count; ++t) out[t] = static_cast<Scalar>(cost(i_begin + t, k - i_begin - t));
  }
}

/// floor(x / 2) and ceil(x / 2) for any sign of x.
inline Eigen::Index floor_half(Eigen::Index x) noexcept { return x >= 0 ? x / 2 : -((-x + 1) / 2); }
inline Eigen::Index ceil_half(Eigen::Index x) noexcept { return x >= 0 ? (x + 1) / 2 : -((-x) / 2); }

/// Range [lo, hi] of i on anti-diagonal k inside the N × M matrix and the band |i - j| <= w.
/// The range is empty when lo > hi.
struct DtwDiagonalRange {
  Eigen::Index base;  ///< max(0, k - M + 1): storage origin of this anti-diagonal
  Eigen::Index lo;
  Eigen::Index hi;
};

inline DtwDiagonalRange dtw_diagonal_range(Eigen::Index k, Eigen::Index n, Eigen::Index m, Eigen::Index w) noexcept {
  DtwDiagonalRange r;
  r.base = std::max<Eigen::Index>(0, k - m + 1);
  r.lo = std::max(r.base, ceil_half(k - w));
  r.hi = std::min(std::min(n - 1, k), floor_half(k + w));
  return r;
}

/// Effective band half-width (a value >= max(N, M) means "no band"); throws when the band cannot
/// reach the end pair.
inline Eigen::Index dtw_effective_band(Eigen::Index n, Eigen::Index m, Eigen::Index band, bool widen, const char* who) {
  const Eigen::Index no_band = std::max(n, m);
  if (band < 0) return no_band;
  const Eigen::Index diff = n > m ? n - m : m - n;
  if (band < diff) {
    if (!widen) {
      std::ostringstream os;
      os << who << ": the band half-width " << band << " is narrower than the length difference |N - M| = |" << n
         << " - " << m << "| = " << diff << ", so the end pair (" << n - 1 << ", " << m - 1
         << ") cannot be reached (set widen_band or use a band >= " << diff << ")";
      throw std::invalid_argument(os.str());
    }
    return std::min(diff, no_band);
  }
  return std::min(band, no_band);
}

/// Words of 64 step bits for an anti-diagonal of `count` cells (one bit plane).
inline Eigen::Index dtw_step_words(Eigen::Index count) noexcept { return count > 0 ? (count + 63) / 64 : 0; }

/// Reusable buffers of the sweep (see DtwWorkspace in learn/dtw.hpp).
/// Path form: the step of each band cell is kept as two bits in two bit planes per anti-diagonal,
/// "from (i-1, j)" and "from (i, j-1)" (neither: diagonal), 64 cells per word; anti-diagonal k owns
/// words [step_offset[k], step_offset[k] + 2 W_k) with W_k = dtw_step_words(count_k), plane "i" first.
/// Two bits instead of a byte per cell: 4× less memory traffic, and the bits come straight from the
/// vector compare masks (movemask) instead of a narrowing of 64-bit lanes to bytes.
template <typename Scalar>
struct DtwBuffers {
  std::vector<Scalar> diagonal[3];
  std::vector<Scalar> cost;
  std::vector<std::uint64_t> step_bits;   // path form: the two bit planes of every anti-diagonal
  std::vector<Eigen::Index> step_offset;  // path form: first word of each anti-diagonal in `step_bits`
  std::vector<Eigen::Index> step_lo;      // path form: lowest i of each anti-diagonal

  void reserve(Eigen::Index n, Eigen::Index m, bool with_path) {
    const auto len = static_cast<std::size_t>(std::min(n, m) + 2);
    for (auto& d : diagonal) d.reserve(len);
    cost.reserve(len);
    if (with_path) {
      // Upper bound of the words of all anti-diagonals: every cell once, plus one partial word per plane.
      const auto diagonals = static_cast<std::size_t>(n + m - 1);
      step_bits.reserve(2 * ((static_cast<std::size_t>(n) * static_cast<std::size_t>(m)) / 64 + diagonals));
      step_offset.reserve(diagonals);
      step_lo.reserve(diagonals);
    }
  }
};

template <typename Scalar>
[[noreturn]] void throw_bad_local_cost(const char* who, Eigen::Index i, Eigen::Index j, const Scalar& value) {
  std::ostringstream os;
  os << who << ": the local cost of pair (" << i << ", " << j << ") is " << value
     << " (it must be finite and >= 0; is an input sample NaN or infinite?)";
  throw std::invalid_argument(os.str());
}

/// One anti-diagonal of the recursion: out[t] = local[t] + min(diag[t], prev[t], prev[t+1]).
/// Returns true when every local[t] is finite and >= 0 (checked in the same pass: one load of each
/// local cost instead of two; the caller throws before the values are used further).
template <typename Scalar>
bool dtw_recurse(const Scalar* RLFD_DTW_RESTRICT diag, const Scalar* RLFD_DTW_RESTRICT prev,
                 const Scalar* RLFD_DTW_RESTRICT local, Scalar* RLFD_DTW_RESTRICT out, Eigen::Index count) noexcept {
  const Scalar largest = std::numeric_limits<Scalar>::max();
  int ok = 1;
  for (Eigen::Index t = 0; t < count; ++t) {
    const Scalar c = local[t];
    const Scalar d = diag[t];
    const Scalar v = prev[t];
    const Scalar h = prev[t + 1];
    const Scalar b1 = v < d ? v : d;
    out[t] = c + (h < b1 ? h : b1);
    ok &= static_cast<int>(c >= Scalar(0)) & static_cast<int>(c <= largest);
  }
  return ok != 0;
}

inline namespace RLFD_SIMD_ISA {

/// dtw_recurse that also records the step of each cell as two bits (see DtwBuffers): bit t of
/// from_i (word t / 64) is set when the minimum came from (i-1, j), bit t of from_j when it came from
/// (i, j-1); ties: diagonal, then (i-1, j), then (i, j-1), a later candidate only when strictly smaller.
/// Each of the dtw_step_words(count) words of both planes is written exactly once (no clearing pass).
/// For float and double the loop runs on the lanes of core/detail/simd.hpp and takes the bits from
/// the compare masks. Why it is exact: the lanes' min(a, b) is "b < a ? b : a", the very select of
/// the scalar recursion, so values, ties and bits are the same.
template <typename Scalar>
bool dtw_recurse_with_step_bits(const Scalar* RLFD_DTW_RESTRICT diag, const Scalar* RLFD_DTW_RESTRICT prev,
                                const Scalar* RLFD_DTW_RESTRICT local, Scalar* RLFD_DTW_RESTRICT out,
                                std::uint64_t* RLFD_DTW_RESTRICT from_i, std::uint64_t* RLFD_DTW_RESTRICT from_j,
                                Eigen::Index count) noexcept {
  const Scalar largest = std::numeric_limits<Scalar>::max();
  int ok = 1;
  for (Eigen::Index t0 = 0, w = 0; t0 < count; t0 += 64, ++w) {
    const Eigen::Index len = count - t0 < 64 ? count - t0 : 64;
    std::uint64_t bits_i = 0;
    std::uint64_t bits_j = 0;
    Eigen::Index s = 0;
    if constexpr (simd::kVectorScalar<Scalar>) {
      using L = simd::Lanes<Scalar>;
      using V = typename L::V;
      static_assert(64 % L::kN == 0, "a word of step bits holds whole vectors");
      typename L::M good = L::mask(true);
      const V zero = L::splat(Scalar(0));
      const V top = L::splat(largest);
      for (; s + L::kN <= len; s += L::kN) {
        const Eigen::Index t = t0 + s;
        const V d = L::load(diag + t);
        const V v = L::load(prev + t);
        const V h = L::load(prev + t + 1);
        const V c = L::load(local + t);
        const V b1 = L::min(d, v);  // v < d ? v : d
        L::store(out + t, c + L::min(b1, h));
        bits_i |= static_cast<std::uint64_t>(L::bits(L::lt(v, d))) << s;
        bits_j |= static_cast<std::uint64_t>(L::bits(L::lt(h, b1))) << s;
        good = good & L::ge(c, zero) & L::le(c, top);
      }
      ok &= static_cast<int>(!L::any(~good));
    }
    for (; s < len; ++s) {
      const Eigen::Index t = t0 + s;
      const Scalar d = diag[t];
      const Scalar v = prev[t];
      const Scalar h = prev[t + 1];
      const bool take_v = v < d;
      const Scalar b1 = take_v ? v : d;
      const bool take_h = h < b1;
      const Scalar c = local[t];
      out[t] = c + (take_h ? h : b1);
      bits_i |= static_cast<std::uint64_t>(take_v) << s;
      bits_j |= static_cast<std::uint64_t>(take_h) << s;
      ok &= static_cast<int>(c >= Scalar(0)) & static_cast<int>(c <= largest);
    }
    from_i[w] = bits_i;
    from_j[w] = bits_j;
  }
  return ok != 0;
}

}  // namespace RLFD_SIMD_ISA

/// The accumulated-cost recursion D(i,j) = c(i,j) + min(D(i-1,j-1), D(i-1,j), D(i,j-1)), D(0,0) = c(0,0),
/// swept by anti-diagonals. Ties: the diagonal predecessor wins, then (i-1, j), then (i, j-1).
/// Returns D(N-1, M-1). With kWithPath the step bits are kept and `path` receives the optimal path.
template <bool kWithPath, typename Scalar, typename Cost, typename PathPair>
Scalar dtw_sweep(const Cost& cost, Eigen::Index n, Eigen::Index m, Eigen::Index w, DtwBuffers<Scalar>& ws,
                 std::vector<PathPair>* path, const char* who) {
  using Index = Eigen::Index;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const Scalar largest = std::numeric_limits<Scalar>::max();
  const Index len = std::min(n, m) + 2;
  for (auto& d : ws.diagonal) d.assign(static_cast<std::size_t>(len), inf);
  ws.cost.resize(static_cast<std::size_t>(len));
  const Index num_diagonals = n + m - 1;

  if constexpr (kWithPath) {
    ws.step_offset.resize(static_cast<std::size_t>(num_diagonals));
    ws.step_lo.resize(static_cast<std::size_t>(num_diagonals));
    Index total = 0;
    for (Index k = 0; k < num_diagonals; ++k) {
      const DtwDiagonalRange r = dtw_diagonal_range(k, n, m, w);
      ws.step_offset[static_cast<std::size_t>(k)] = total;
      ws.step_lo[static_cast<std::size_t>(k)] = r.lo;
      total += 2 * dtw_step_words(r.hi - r.lo + 1);
    }
    ws.step_bits.resize(static_cast<std::size_t>(total));
  }

  Scalar* prev2 = ws.diagonal[0].data();  // anti-diagonal k - 2
  Scalar* prev1 = ws.diagonal[1].data();  // anti-diagonal k - 1
  Scalar* cur = ws.diagonal[2].data();
  Index base2 = 0;
  Index base1 = 0;
  prev2[0] = Scalar(0);  // the virtual cell (-1, -1) on anti-diagonal -2: D = 0 starts the recursion
  Scalar* const c = ws.cost.data();

  for (Index k = 0; k < num_diagonals; ++k) {
    const DtwDiagonalRange r = dtw_diagonal_range(k, n, m, w);
    const Index count = r.hi - r.lo + 1;
    if (count > 0) {
      fill_cost_strip<Scalar>(cost, r.lo, k, count, c);
      // Predecessors of (i, j): (i-1, j-1) on k-2 at i-1; (i-1, j) on k-1 at i-1; (i, j-1) on k-1 at i.
      const Scalar* from_diag = prev2 + (r.lo - base2);
      const Scalar* from_prev = prev1 + (r.lo - base1);
      Scalar* out = cur + (r.lo - r.base + 1);
      bool valid;
      if constexpr (kWithPath) {
        std::uint64_t* const bits = ws.step_bits.data() + ws.step_offset[static_cast<std::size_t>(k)];
        valid = dtw_recurse_with_step_bits(from_diag, from_prev, c, out, bits, bits + dtw_step_words(count), count);
      } else {
        valid = dtw_recurse(from_diag, from_prev, c, out, count);
      }
      if (!valid) {
        for (Index t = 0; t < count; ++t) {
          if (!(c[t] >= Scalar(0) && c[t] <= largest)) {
            throw_bad_local_cost(who, r.lo + t, k - r.lo - t, c[t]);
          }
        }
      }
    }
    // Sentinels on both sides of the computed range: the next two anti-diagonals read only
    // positions lo-1 .. hi+1 of this one.
    const Index left = r.lo - 1 - r.base + 1;
    const Index right = r.hi + 1 - r.base + 1;
    if (left >= 0 && left < len) cur[left] = inf;
    if (right >= 0 && right < len) cur[right] = inf;

    Scalar* const recycled = prev2;
    prev2 = prev1;
    base2 = base1;
    prev1 = cur;
    base1 = r.base;
    cur = recycled;
  }
  const Scalar total = prev1[(n - 1) - base1 + 1];

  if constexpr (kWithPath) {
    path->clear();
    Index i = n - 1;
    Index j = m - 1;
    path->push_back(PathPair{i, j});
    while (i > 0 || j > 0) {
      const Index k = i + j;
      const DtwDiagonalRange r = dtw_diagonal_range(k, n, m, w);
      const Index t = i - ws.step_lo[static_cast<std::size_t>(k)];
      const std::uint64_t* const bits = ws.step_bits.data() + ws.step_offset[static_cast<std::size_t>(k)];
      const std::uint64_t word_i = bits[t / 64];
      const std::uint64_t word_j = bits[dtw_step_words(r.hi - r.lo + 1) + t / 64];
      if ((word_j >> (t % 64)) & 1U) {
        --j;  // from (i, j-1)
      } else if ((word_i >> (t % 64)) & 1U) {
        --i;  // from (i-1, j)
      } else {
        --i;  // diagonal
        --j;
      }
      path->push_back(PathPair{i, j});
    }
    std::reverse(path->begin(), path->end());
  }
  return total;
}

}  // namespace detail
}  // namespace rlfd
