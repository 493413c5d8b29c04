#!/usr/bin/env bash
# A short, bounded fuzz run of every libFuzzer target (clang, ASan + UBSan), seeded with the
# regression corpus. A crash leaves its input in build-fuzz/crashes/ (add it to
# tests/regressions/meshes once fixed).
#   scripts/fuzz.sh [SECONDS_PER_TARGET]     (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
seconds=${1:-30}
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DISOCORR_FUZZ=ON \
  -DISOCORR_BUILD_TESTS=OFF
cmake --build build-fuzz -j"$(nproc)" --target isocorr_fuzz_mesh_reader isocorr_fuzz_request
mkdir -p build-fuzz/crashes build-fuzz/corpus-mesh build-fuzz/corpus-request
# Seeds: each regression file with its format byte (0 off, 1 obj, 2 ply, 3 stl).
for f in tests/regressions/meshes/*; do
  case "$f" in *.off) b='\x00' ;; *.obj) b='\x01' ;; *.ply) b='\x02' ;; *.stl) b='\x03' ;; *) continue ;; esac
  { printf "$b"; cat "$f"; } > "build-fuzz/corpus-mesh/$(basename "$f")"
done
build-fuzz/fuzz/isocorr_fuzz_mesh_reader -seed=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/crashes/ build-fuzz/corpus-mesh
build-fuzz/fuzz/isocorr_fuzz_request -seed=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/crashes/ build-fuzz/corpus-request
echo "fuzz: no crash in ${seconds}s per target"
