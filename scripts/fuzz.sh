#!/usr/bin/env bash
# A short, bounded fuzz run of every libFuzzer target (clang, ASan + UBSan), seeded with the
# regression corpus. A crash, hang or out-of-memory input is copied into the corpus at once
# (tests/regressions/meshes/fuzz-<sha1>.<format> or tests/regressions/requests/fuzz-<sha1>.pb),
# where the regression tests replay it from then on; the run then fails.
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
for f in tests/regressions/requests/*; do
  case "$f" in
    *.pb) cp "$f" build-fuzz/corpus-request/ ;;
    *.textproto) protoc --encode=isocorr.v1.SubmitJobRequest -I proto proto/isocorr/v1/correspondence.proto \
                   < "$f" > "build-fuzz/corpus-request/$(basename "$f" .textproto).pb" ;;
  esac
done
# Keeps every artifact libFuzzer left in build-fuzz/crashes/ as a regression input.
keep_artifacts() {
  local kind=$1 found=0
  for a in build-fuzz/crashes/*; do
    [ -f "$a" ] || continue
    found=1
    local sha
    sha=$(sha1sum "$a" | cut -c1-16)
    if [ "$kind" = mesh ]; then
      local ext
      case $(( $(od -An -tu1 -N1 "$a" | tr -d ' ') % 4 )) in 0) ext=off ;; 1) ext=obj ;; 2) ext=ply ;; 3) ext=stl ;; esac
      tail -c +2 "$a" > "tests/regressions/meshes/fuzz-$sha.$ext"
      echo "fuzz: kept tests/regressions/meshes/fuzz-$sha.$ext" >&2
    else
      cp "$a" "tests/regressions/requests/fuzz-$sha.pb"
      echo "fuzz: kept tests/regressions/requests/fuzz-$sha.pb" >&2
    fi
    rm -f "$a"
  done
  return $found
}
rm -f build-fuzz/crashes/*
status=0
build-fuzz/fuzz/isocorr_fuzz_mesh_reader -seed=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/crashes/ build-fuzz/corpus-mesh || status=1
keep_artifacts mesh || status=1
build-fuzz/fuzz/isocorr_fuzz_request -seed=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix=build-fuzz/crashes/ build-fuzz/corpus-request || status=1
keep_artifacts request || status=1
if [ "$status" -ne 0 ]; then
  echo "fuzz: a target crashed, hung or ran out of memory; its input is in tests/regressions (fix, then commit it)" >&2
  exit 1
fi
echo "fuzz: no crash in ${seconds}s per target"
