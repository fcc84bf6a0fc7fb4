#pragma once
/// \file
/// Register-blocked kernels of the quadratic-feature EM path (learn/detail/em_engine.hpp). The
/// features of a chunk of C samples are stored feature-major (row f holds feature f of the C samples,
/// contiguous), so both products of an EM iteration run over one chunk while it is in L1 and neither
/// operand needs the repacking a general matrix product does:
///   E-step: L(i, c) = Σ_f W(i, f) φ_f(c)            (log π_i N(x_c | μ_i, Σ_i) of every component)
///   M-step: G(f, i) += Σ_c φ_f(c) R(i, c)           (zeroth, first and second moments)
/// The M-step accumulates in one SIMD packet per (f, i), reduced once after the last chunk.
/// Written on Eigen's packet primitives, so they follow the target's vector width (or a scalar
/// fallback); generic over Scalar for arithmetic types with Eigen packet support.

#include <Eigen/Core>

namespace rlfd {
namespace detail {

template <typename Scalar>
struct EmPacket {
  using type = typename Eigen::internal::packet_traits<Scalar>::type;
  static constexpr int size = Eigen::internal::packet_traits<Scalar>::size;
};

/// Columns of a feature chunk: a multiple of two packets for every vector width Eigen supports.
constexpr Eigen::Index kEmFeatureChunk = 64;

/// Rows i0 … i0 + IB − 1 of L = W·Φ for one chunk: `w` points at W(i0, 0) (row stride `w_stride`),
/// `feat` at the chunk's nf × C feature block, `out` at L(i0, 0) (row stride `out_stride`).
template <typename Scalar, int IB>
inline void em_logdens_rows(const Scalar* w, Eigen::Index w_stride, const Scalar* feat, Eigen::Index nf, Scalar* out,
                            Eigen::Index out_stride) noexcept {
  using P = typename EmPacket<Scalar>::type;
  constexpr Eigen::Index ps = EmPacket<Scalar>::size;
  constexpr Eigen::Index c_len = kEmFeatureChunk;
  for (Eigen::Index c0 = 0; c0 < c_len; c0 += 2 * ps) {
    P a0[IB], a1[IB];
    for (int ii = 0; ii < IB; ++ii) {
      a0[ii] = Eigen::internal::pset1<P>(Scalar(0));
      a1[ii] = a0[ii];
    }
    const Scalar* fp = feat + c0;
    for (Eigen::Index f = 0; f < nf; ++f, fp += c_len) {
      const P x0 = Eigen::internal::ploadu<P>(fp);
      const P x1 = Eigen::internal::ploadu<P>(fp + ps);
      for (int ii = 0; ii < IB; ++ii) {
        const P wv = Eigen::internal::pset1<P>(w[ii * w_stride + f]);
        a0[ii] = Eigen::internal::pmadd(wv, x0, a0[ii]);
        a1[ii] = Eigen::internal::pmadd(wv, x1, a1[ii]);
      }
    }
    for (int ii = 0; ii < IB; ++ii) {
      Eigen::internal::pstoreu(out + ii * out_stride + c0, a0[ii]);
      Eigen::internal::pstoreu(out + ii * out_stride + c0 + ps, a1[ii]);
    }
  }
}

/// L = W·Φ for one chunk, all K rows (blocks of six rows, then the remainder).
template <typename Scalar>
inline void em_logdens_chunk(const Scalar* w, Eigen::Index k_count, Eigen::Index nf, const Scalar* feat,
                             Scalar* out) noexcept {
  constexpr Eigen::Index c_len = kEmFeatureChunk;
  Eigen::Index i0 = 0;
  for (; i0 + 6 <= k_count; i0 += 6) em_logdens_rows<Scalar, 6>(w + i0 * nf, nf, feat, nf, out + i0 * c_len, c_len);
  const Scalar* wr = w + i0 * nf;
  Scalar* o = out + i0 * c_len;
  switch (k_count - i0) {
    case 5: em_logdens_rows<Scalar, 5>(wr, nf, feat, nf, o, c_len); break;
    case 4: em_logdens_rows<Scalar, 4>(wr, nf, feat, nf, o, c_len); break;
    case 3: em_logdens_rows<Scalar, 3>(wr, nf, feat, nf, o, c_len); break;
    case 2: em_logdens_rows<Scalar, 2>(wr, nf, feat, nf, o, c_len); break;
    case 1: em_logdens_rows<Scalar, 1>(wr, nf, feat, nf, o, c_len); break;
    default: break;
  }
}

/// Packet accumulators acc(f, i) += φ_f ∘ R_i over one chunk for features f0 … f0 + FB − 1 and the IB
/// components active[0 … IB − 1]: `feat` points at φ_{f0}, `r` at R(0, 0) (row stride C), `acc` at the
/// accumulator of (f0, 0); the accumulators of one feature are contiguous (K packets), `acc_f_stride` apart.
template <typename Scalar, int FB, int IB>
inline void em_moments_block(const Scalar* feat, const Scalar* r, const Eigen::Index* active, Scalar* acc,
                             Eigen::Index acc_f_stride) noexcept {
  using P = typename EmPacket<Scalar>::type;
  constexpr Eigen::Index ps = EmPacket<Scalar>::size;
  constexpr Eigen::Index c_len = kEmFeatureChunk;
  const Scalar* rr[IB];
  Scalar* ac[IB];
  for (int ii = 0; ii < IB; ++ii) {
    rr[ii] = r + active[ii] * c_len;
    ac[ii] = acc + active[ii] * ps;
  }
  P a[FB][IB];
  for (int ff = 0; ff < FB; ++ff)
    for (int ii = 0; ii < IB; ++ii) a[ff][ii] = Eigen::internal::ploadu<P>(ac[ii] + ff * acc_f_stride);
  for (Eigen::Index c = 0; c < c_len; c += ps) {
    P x[FB];
    for (int ff = 0; ff < FB; ++ff) x[ff] = Eigen::internal::ploadu<P>(feat + ff * c_len + c);
    for (int ii = 0; ii < IB; ++ii) {
      const P rv = Eigen::internal::ploadu<P>(rr[ii] + c);
      for (int ff = 0; ff < FB; ++ff) a[ff][ii] = Eigen::internal::pmadd(x[ff], rv, a[ff][ii]);
    }
  }
  for (int ff = 0; ff < FB; ++ff)
    for (int ii = 0; ii < IB; ++ii) Eigen::internal::pstoreu(ac[ii] + ff * acc_f_stride, a[ff][ii]);
}

template <typename Scalar, int FB>
inline void em_moments_features(const Scalar* feat, const Scalar* r, const Eigen::Index* active, Eigen::Index n_active,
                                Eigen::Index k_count, Scalar* acc) noexcept {
  constexpr Eigen::Index ps = EmPacket<Scalar>::size;
  const Eigen::Index fs = k_count * ps;
  Eigen::Index t = 0;
  for (; t + 5 <= n_active; t += 5) em_moments_block<Scalar, FB, 5>(feat, r, active + t, acc, fs);
  switch (n_active - t) {
    case 4: em_moments_block<Scalar, FB, 4>(feat, r, active + t, acc, fs); break;
    case 3: em_moments_block<Scalar, FB, 3>(feat, r, active + t, acc, fs); break;
    case 2: em_moments_block<Scalar, FB, 2>(feat, r, active + t, acc, fs); break;
    case 1: em_moments_block<Scalar, FB, 1>(feat, r, active + t, acc, fs); break;
    default: break;
  }
}

/// acc += Φ·Rᵀ (as packets) for one chunk: Φ nf × C, R K × C (both row-major with stride C), acc
/// nf × K packets. Only the components listed in `active` are accumulated: a component whose
/// responsibilities are all exactly zero on the chunk adds exactly nothing, and is left out.
template <typename Scalar>
inline void em_moments_chunk(const Scalar* feat, Eigen::Index nf, const Scalar* r, const Eigen::Index* active,
                             Eigen::Index n_active, Eigen::Index k_count, Scalar* acc) noexcept {
  constexpr Eigen::Index ps = EmPacket<Scalar>::size;
  constexpr Eigen::Index c_len = kEmFeatureChunk;
  const Eigen::Index fs = k_count * ps;
  Eigen::Index f0 = 0;
  for (; f0 + 2 <= nf; f0 += 2)
    em_moments_features<Scalar, 2>(feat + f0 * c_len, r, active, n_active, k_count, acc + f0 * fs);
  if (f0 < nf) em_moments_features<Scalar, 1>(feat + f0 * c_len, r, active, n_active, k_count, acc + f0 * fs);
}

/// Horizontal sum of the packet accumulator of (f, i).
template <typename Scalar>
inline Scalar em_reduce_packet(const Scalar* acc) noexcept {
  using P = typename EmPacket<Scalar>::type;
  return Eigen::internal::predux(Eigen::internal::ploadu<P>(acc));
}

}  // namespace detail
}  // namespace rlfd
