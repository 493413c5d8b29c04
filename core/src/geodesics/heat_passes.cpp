#define ISOCORR_HEAT_PASSES_TARGET baseline
#include "heat_passes_body.h"

namespace isocorr::heat_passes {
namespace {
bool has_avx() {
  static const bool yes = __builtin_cpu_supports("avx");
  return yes;
}
}  // namespace

template <int K>
ForwardPass forward_pass() {
  return has_avx() ? avx::forward<K> : baseline::forward<K>;
}
template <int K>
BackwardPass backward_pass() {
  return has_avx() ? avx::backward<K> : baseline::backward<K>;
}
template <int K>
DivergencePass divergence_pass() {
  return has_avx() ? avx::divergence<K> : baseline::divergence<K>;
}
template ForwardPass forward_pass<1>();
template ForwardPass forward_pass<2>();
template ForwardPass forward_pass<4>();
template ForwardPass forward_pass<8>();
template BackwardPass backward_pass<1>();
template BackwardPass backward_pass<2>();
template BackwardPass backward_pass<4>();
template BackwardPass backward_pass<8>();
template DivergencePass divergence_pass<1>();
template DivergencePass divergence_pass<2>();
template DivergencePass divergence_pass<4>();
template DivergencePass divergence_pass<8>();

}  // namespace isocorr::heat_passes
