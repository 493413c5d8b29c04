#!/usr/bin/env bash
# Installs what is missing, builds isocorr and matches two poses of a procedural creature
# that the project generates itself (exact ground truth: identity on vertex ids).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target isocorr
out=build/demo
mkdir -p "$out"
build/client/isocorr generate creature "$out/rest.off" --level 5
build/client/isocorr generate creature "$out/bent.ply" --level 5 --pose 1 --binary
build/client/isocorr match "$out/rest.off" "$out/bent.ply" --samples 100 --seed 1 \
  --gt-identity --pairs "$out/rest_bent.pairs" --json "$out/rest_bent.json"
build/client/isocorr render "$out/rest.off" "$out/bent.ply" "$out/rest_bent.pairs" --png "$out/rest_bent.png"
echo "pairs: $out/rest_bent.pairs   full result: $out/rest_bent.json   picture: $out/rest_bent.png"
