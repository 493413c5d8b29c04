#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (every test), then the
# concurrent parts (the daemon and its clients) under ThreadSanitizer.
#   scripts/sanitize.sh [asan|tsan|all]     (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
what=${1:-all}
if [ "$what" = asan ] || [ "$what" = all ]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DISOCORR_SANITIZE=ON
  cmake --build build-asan -j"$(nproc)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions="$PWD/scripts/lsan.supp" \
    ctest --test-dir build-asan --output-on-failure -j"$(nproc)"
fi
if [ "$what" = tsan ] || [ "$what" = all ]; then
  cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DISOCORR_TSAN=ON
  cmake --build build-tsan -j"$(nproc)"
  TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions="$PWD/scripts/tsan.supp" \
    ctest --test-dir build-tsan --output-on-failure -j"$(nproc)" -R 'Server|ClientCli|Recovery|Correspondence|GeneticAlgorithm|MeshIo|MeshLayout|MeshStore|RequestCorpus|Metrics'
fi
