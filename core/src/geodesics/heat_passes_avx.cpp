// The AVX build of the solve's passes (heat_passes.h); compiled with -mavx, run only where
// the processor has AVX.
#define ISOCORR_HEAT_PASSES_TARGET avx
#include "heat_passes_body.h"
