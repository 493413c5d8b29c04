// The passes of heat_passes.h, compiled once per instruction set: included by
// heat_passes.cpp (baseline) and heat_passes_avx.cpp (-mavx) with ISOCORR_HEAT_PASSES_TARGET naming
// the namespace. Only raw arrays and intrinsics here: an inline function of the standard
// library instantiated in the AVX build could be linked into baseline code.
#include <cstring>

#if defined(__AVX__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "heat_passes.h"

namespace isocorr::heat_passes::ISOCORR_HEAT_PASSES_TARGET {
namespace {

// y[r] -= l * z[r] for r < K: the product rounded, then the difference, per entry.
template <int K>
[[gnu::always_inline]] inline void subtract_scaled(double* y, double l, const double* z) {
  int r = 0;
#if defined(__AVX__)
  const __m256d l4 = _mm256_set1_pd(l);
  for (; r + 4 <= K; r += 4) _mm256_storeu_pd(y + r, _mm256_sub_pd(_mm256_loadu_pd(y + r), _mm256_mul_pd(l4, _mm256_loadu_pd(z + r))));
#endif
#if defined(__SSE2__)
  const __m128d l2 = _mm_set1_pd(l);
  for (; r + 2 <= K; r += 2) _mm_storeu_pd(y + r, _mm_sub_pd(_mm_loadu_pd(y + r), _mm_mul_pd(l2, _mm_loadu_pd(z + r))));
#endif
  for (; r < K; ++r) y[r] -= l * z[r];
}

// One face's share of the divergence for K right-hand sides (the Faces contract in
// heat_passes.h): the gradient from the corners' u, normalised, dotted with the corners'
// divergence vectors and added to d0, d1, d2. Each right-hand side sees the same operations in
// the same order whatever the vector width.
template <int K>
[[gnu::always_inline]] inline void face_divergence(const double* gv, const double* dv, const double* u0, const double* u1,
                                                   const double* u2, double* d0, double* d1, double* d2) {
  int r = 0;
#if defined(__AVX__)
  for (; r + 4 <= K; r += 4) {
    const __m256d a0 = _mm256_loadu_pd(u0 + r), a1 = _mm256_loadu_pd(u1 + r), a2 = _mm256_loadu_pd(u2 + r);
    const auto dot3 = [&](int c) {  // u0 gv[c] + u1 gv[3 + c] + u2 gv[6 + c], left to right
      return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a0, _mm256_set1_pd(gv[c])), _mm256_mul_pd(a1, _mm256_set1_pd(gv[3 + c]))),
                           _mm256_mul_pd(a2, _mm256_set1_pd(gv[6 + c])));
    };
    const __m256d gx = dot3(0), gy = dot3(1), gz = dot3(2);
    const __m256d len2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(gx, gx), _mm256_mul_pd(gy, gy)), _mm256_mul_pd(gz, gz));
    const __m256d ok = _mm256_cmp_pd(len2, _mm256_setzero_pd(), _CMP_GT_OQ);  // false for zero and NaN
    const __m256d safe = _mm256_or_pd(_mm256_and_pd(ok, len2), _mm256_andnot_pd(ok, _mm256_set1_pd(1.0)));
    const __m256d s = _mm256_div_pd(_mm256_set1_pd(-1.0), _mm256_sqrt_pd(safe));
    const __m256d xx = _mm256_mul_pd(gx, s), xy = _mm256_mul_pd(gy, s), xz = _mm256_mul_pd(gz, s);
    const auto share = [&](int c, double* d) {  // d += ok ? dv[c] xx + dv[c + 1] xy + dv[c + 2] xz : +0
      const __m256d v = _mm256_add_pd(
          _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(dv[c]), xx), _mm256_mul_pd(_mm256_set1_pd(dv[c + 1]), xy)),
          _mm256_mul_pd(_mm256_set1_pd(dv[c + 2]), xz));
      _mm256_storeu_pd(d + r, _mm256_add_pd(_mm256_loadu_pd(d + r), _mm256_and_pd(ok, v)));
    };
    share(0, d0);
    share(3, d1);
    share(6, d2);
  }
#endif
#if defined(__SSE2__)
  for (; r + 2 <= K; r += 2) {
    const __m128d a0 = _mm_loadu_pd(u0 + r), a1 = _mm_loadu_pd(u1 + r), a2 = _mm_loadu_pd(u2 + r);
    const auto dot3 = [&](int c) {
      return _mm_add_pd(_mm_add_pd(_mm_mul_pd(a0, _mm_set1_pd(gv[c])), _mm_mul_pd(a1, _mm_set1_pd(gv[3 + c]))),
                        _mm_mul_pd(a2, _mm_set1_pd(gv[6 + c])));
    };
    const __m128d gx = dot3(0), gy = dot3(1), gz = dot3(2);
    const __m128d len2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(gx, gx), _mm_mul_pd(gy, gy)), _mm_mul_pd(gz, gz));
    const __m128d ok = _mm_cmpgt_pd(len2, _mm_setzero_pd());
    const __m128d safe = _mm_or_pd(_mm_and_pd(ok, len2), _mm_andnot_pd(ok, _mm_set1_pd(1.0)));
    const __m128d s = _mm_div_pd(_mm_set1_pd(-1.0), _mm_sqrt_pd(safe));
    const __m128d xx = _mm_mul_pd(gx, s), xy = _mm_mul_pd(gy, s), xz = _mm_mul_pd(gz, s);
    const auto share = [&](int c, double* d) {
      const __m128d v = _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(dv[c]), xx), _mm_mul_pd(_mm_set1_pd(dv[c + 1]), xy)),
                                   _mm_mul_pd(_mm_set1_pd(dv[c + 2]), xz));
      _mm_storeu_pd(d + r, _mm_add_pd(_mm_loadu_pd(d + r), _mm_and_pd(ok, v)));
    };
    share(0, d0);
    share(3, d1);
    share(6, d2);
  }
#endif
  for (; r < K; ++r) {
    const double gx = u0[r] * gv[0] + u1[r] * gv[3] + u2[r] * gv[6];
    const double gy = u0[r] * gv[1] + u1[r] * gv[4] + u2[r] * gv[7];
    const double gz = u0[r] * gv[2] + u1[r] * gv[5] + u2[r] * gv[8];
    const double len2 = gx * gx + gy * gy + gz * gz;
    if (!(len2 > 0)) continue;
    const double s = -1.0 / __builtin_sqrt(len2);
    const double xx = gx * s, xy = gy * s, xz = gz * s;
    d0[r] += dv[0] * xx + dv[1] * xy + dv[2] * xz;
    d1[r] += dv[3] * xx + dv[4] * xy + dv[5] * xz;
    d2[r] += dv[6] * xx + dv[7] * xy + dv[8] * xz;
  }
}

}  // namespace

template <int K>
void divergence(const Faces& faces, const double* u, double* div, const std::uint32_t* face_ids, std::size_t n,
                const std::uint8_t* side, std::uint8_t only) {
  double scratch[K] = {};  // the shares of corners that do not receive
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t f = face_ids ? face_ids[k] : k;
    const std::uint32_t* c = faces.corners + 3 * f;
    double gv[9], dv[9];
    for (int a = 0; a < 9; ++a) {
      gv[a] = faces.gradient[9 * f + static_cast<std::size_t>(a)];
      dv[a] = faces.divergence[9 * f + static_cast<std::size_t>(a)];
    }
    double* sink[3];
    for (int a = 0; a < 3; ++a) sink[a] = !side || side[c[a]] == only ? div + std::size_t{c[a]} * K : scratch;
    face_divergence<K>(gv, dv, u + std::size_t{c[0]} * K, u + std::size_t{c[1]} * K, u + std::size_t{c[2]} * K, sink[0],
                       sink[1], sink[2]);
  }
}

template <int K>
void forward(const Columns& f, double* x, const std::int32_t* cols, std::size_t n_cols, const std::int32_t* lo,
             const std::int32_t* hi) {
  for (std::size_t k = 0; k < n_cols; ++k) {
    const std::size_t j = cols ? static_cast<std::size_t>(cols[k]) : k;
    const std::size_t s = static_cast<std::size_t>(f.super_of[j]);
    const std::int32_t e0 = lo ? lo[j] : 0;
    const std::int32_t e1 = hi ? hi[j] : f.start[j + 1] - f.start[j];
    if (e0 >= e1) continue;
    double xj[K];
    std::memcpy(xj, x + j * K, sizeof xj);
    const float* lv = f.value + f.start[j];
    const std::int32_t inside = f.first[s + 1] - static_cast<std::int32_t>(j) - 1;
    std::int32_t e = e0;
    const std::int32_t inside_end = e1 < inside ? e1 : inside;
    for (; e < inside_end; ++e) subtract_scaled<K>(x + (j + 1 + static_cast<std::size_t>(e)) * K, lv[e], xj);
    const std::int32_t* pr = f.pattern + f.pattern_start[s] - inside;
    for (; e < e1; ++e) subtract_scaled<K>(x + static_cast<std::size_t>(pr[e]) * K, lv[e], xj);
  }
}

template <int K>
void backward(const Columns& f, double* x, const std::int32_t* cols, std::size_t n_cols) {
  for (std::size_t k = n_cols; k-- > 0;) {
    const std::size_t j = cols ? static_cast<std::size_t>(cols[k]) : k;
    const std::size_t s = static_cast<std::size_t>(f.super_of[j]);
    double acc[K];
    std::memcpy(acc, x + j * K, sizeof acc);
    const float* lv = f.value + f.start[j];
    const std::size_t last = static_cast<std::size_t>(f.first[s + 1]);
    for (std::size_t i = j + 1; i < last; ++i, ++lv) subtract_scaled<K>(acc, *lv, x + i * K);
    for (const std::int32_t *pr = f.pattern + f.pattern_start[s], *pe = f.pattern + f.pattern_start[s + 1]; pr < pe;
         ++pr, ++lv) {
      subtract_scaled<K>(acc, *lv, x + static_cast<std::size_t>(*pr) * K);
    }
    std::memcpy(x + j * K, acc, sizeof acc);
  }
}

#define ISOCORR_HEAT_PASSES_INSTANTIATE(K)                                                                        \
  template void forward<K>(const Columns&, double*, const std::int32_t*, std::size_t, const std::int32_t*, \
                           const std::int32_t*);                                                           \
  template void backward<K>(const Columns&, double*, const std::int32_t*, std::size_t);                   \
  template void divergence<K>(const Faces&, const double*, double*, const std::uint32_t*, std::size_t,       \
                              const std::uint8_t*, std::uint8_t);
ISOCORR_HEAT_PASSES_INSTANTIATE(1)
ISOCORR_HEAT_PASSES_INSTANTIATE(2)
ISOCORR_HEAT_PASSES_INSTANTIATE(4)
ISOCORR_HEAT_PASSES_INSTANTIATE(8)
#undef ISOCORR_HEAT_PASSES_INSTANTIATE

}  // namespace isocorr::heat_passes::ISOCORR_HEAT_PASSES_TARGET
