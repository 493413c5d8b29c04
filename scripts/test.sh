#!/usr/bin/env bash
# Installs what is missing, builds everything and runs every test (the README's test command;
# .ci/run calls exactly this).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DISOCORR_WARNINGS_AS_ERRORS=ON
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
# A short, bounded fuzz run of the mesh readers and request validation (clang, libFuzzer).
bash scripts/fuzz.sh 20
