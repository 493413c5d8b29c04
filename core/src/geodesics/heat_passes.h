#pragma once
// The heat method's inner loops (heat_geodesics.cpp) for K right-hand sides at once: the column
// passes of its L D L^T solves and the divergence of the normalised gradient, face by face.
// Built twice, for the baseline x86-64 (SSE2) and for AVX, and picked at run time. Both make the
// same IEEE operations in the same order on every entry (AVX has no fused multiply-add; the
// vectors only take more right-hand sides an instruction), so the results are the same bit for
// bit on any processor. Private to core/src/geodesics.

#include <cstddef>
#include <cstdint>

namespace isocorr::heat_passes {

// A supernodal factor's arrays (LdltFactor in heat_geodesics.cpp): column j's values start[j]
// .. start[j + 1] - 1, the first rows inside its supernode (implicit: j + 1, j + 2, ...), then
// the supernode's pattern.
struct Columns {
  const std::int32_t* start;
  const float* value;
  const std::int32_t* first;          // supernode s: columns first[s] .. first[s + 1] - 1
  const std::int32_t* pattern_start;  // its rows below them: pattern[pattern_start[s] ..]
  const std::int32_t* pattern;
  const std::int32_t* super_of;       // supernode of each column
};

// Forward pass over columns cols[0 .. n_cols) in that order (cols null: columns 0 .. n_cols - 1):
// x[i] -= L(i, j) x[j] for column j's entries lo[j] .. hi[j] - 1 (lo null: from 0; hi null: to
// its last). x is n x K, row-major. O(entries visited x K).
using ForwardPass = void (*)(const Columns&, double* x, const std::int32_t* cols, std::size_t n_cols,
                             const std::int32_t* lo, const std::int32_t* hi);
// Backward pass over columns cols[n_cols - 1] down to cols[0] (cols null: n_cols - 1 .. 0):
// x[j] -= L(i, j) x[i] over column j's rows, ascending.
using BackwardPass = void (*)(const Columns&, double* x, const std::int32_t* cols, std::size_t n_cols);

// The divergence of X = -grad u / |grad u| over faces face_ids[0 .. n) in that order (face_ids
// null: faces 0 .. n - 1), added to div (n_vertices x K, row-major) at each face's corners.
// Face f: corners faces[3 f ..], in the factors' order; per corner c, gradient[9 f + 3 c ..]
// dotted with the corners' u gives the face's gradient, divergence[9 f + 3 c ..] dotted with
// the unit field gives c's share. A face whose gradient vanishes (or is not a number) adds
// nothing. `side` (null: every corner receives): a corner receives only when side[corner] is
// `only`. O(faces visited x K).
struct Faces {
  const std::uint32_t* corners;
  const float* gradient;
  const float* divergence;
};
using DivergencePass = void (*)(const Faces&, const double* u, double* div, const std::uint32_t* face_ids, std::size_t n,
                                const std::uint8_t* side, std::uint8_t only);

// The passes for K = 1, 2, 4 or 8 right-hand sides, for this processor (AVX when it has it).
template <int K>
ForwardPass forward_pass();
template <int K>
BackwardPass backward_pass();
template <int K>
DivergencePass divergence_pass();

// The two builds' passes, for the dispatch above and its test.
namespace baseline {
template <int K>
void forward(const Columns&, double*, const std::int32_t*, std::size_t, const std::int32_t*, const std::int32_t*);
template <int K>
void backward(const Columns&, double*, const std::int32_t*, std::size_t);
template <int K>
void divergence(const Faces&, const double*, double*, const std::uint32_t*, std::size_t, const std::uint8_t*, std::uint8_t);
}  // namespace baseline
namespace avx {
template <int K>
void forward(const Columns&, double*, const std::int32_t*, std::size_t, const std::int32_t*, const std::int32_t*);
template <int K>
void backward(const Columns&, double*, const std::int32_t*, std::size_t);
template <int K>
void divergence(const Faces&, const double*, double*, const std::uint32_t*, std::size_t, const std::uint8_t*, std::uint8_t);
}  // namespace avx

}  // namespace isocorr::heat_passes
