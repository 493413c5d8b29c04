#!/usr/bin/env bash
# Installs what is missing, builds everything and runs every test (the README's test command;
# .ci/run calls exactly this).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DISOCORR_WARNINGS_AS_ERRORS=ON
cmake --build build -j"$(nproc)"
# A throwaway PostgreSQL for the shared-queue tests ($ISOCORR_TEST_DATABASE); without a server
# they skip with a message.
pg_dir=$(mktemp -d /tmp/isocorr_pg.XXXXXX)
chmod 755 "$pg_dir"
if uri=$(bash scripts/postgres.sh start "$pg_dir" | tail -n 1); then
  export ISOCORR_TEST_DATABASE="$uri"
  trap 'bash scripts/postgres.sh stop "$pg_dir" || true; rm -rf "$pg_dir"' EXIT
else
  echo "test.sh: PostgreSQL did not start; its tests skip" >&2
fi
ctest --test-dir build --output-on-failure -j"$(nproc)"
# A short, bounded fuzz run of the mesh readers and request validation (clang, libFuzzer).
bash scripts/fuzz.sh 20
