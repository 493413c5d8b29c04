#!/usr/bin/env bash
# The image for real: builds docker/Dockerfile (with Docker where there is one, else Debian's
# podman with runc), starts PostgreSQL and three daemons as containers, and runs the kill -9 test
# of tests/server/shared_queue_test.py through them (9 jobs submitted to the first daemon; the
# first or the second is killed while it holds a running job's lease; all 9 succeed, `get`
# through the other two equals a local match run in the image, a watcher on the third sees every
# job end, none ends twice). The client's calls run in one more container of the image (`exec`
# per call), on jobs of 300 samples: long enough that the nine are still queued or running when
# the last submission returns.
#
#   scripts/container_test.sh            (as root; not part of scripts/test.sh: the image build
#                                         alone takes 7+ minutes of two cores)
#
# What it takes on a machine without an image registry (this one): the Debian 12 base is made
# with `debootstrap --variant=minbase bookworm` from the machine's own Debian mirror and imported
# as debian:12 and debian:12-slim; /etc/containers/containers.conf gets `default_ulimits = []`
# (no CAP_SYS_RESOURCE to raise limits); podman runs with `--runtime runc` (crun refuses hybrid
# cgroups); builds use `--network host` (for apt), and the containers share the host's network.
# Everything it starts is removed at the end: the PostgreSQL container (isocorr-ct-postgres-PID)
# here, the daemons' and the client's (isocorr-killPID-*) by the test.
set -euo pipefail
cd "$(dirname "$0")/.."
tag=isocorr:ct
pg_tag=isocorr-postgres:ct
pg_name=isocorr-ct-postgres-$$
work=$(mktemp -d /tmp/isocorr_ct.XXXXXX)

need=()
for tool in debootstrap:debootstrap psql:postgresql-client python3:python3; do
  command -v "${tool%%:*}" >/dev/null || need+=("${tool#*:}")
done
if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
  engine=(docker)
else
  command -v podman >/dev/null || need+=(podman)
  command -v runc >/dev/null || need+=(runc)
  engine=(podman --runtime runc)
fi
if ((${#need[@]})); then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
if [[ ${engine[0]} == podman ]]; then
  conf=/etc/containers/containers.conf
  if ! grep -qs '^[[:space:]]*default_ulimits' "$conf"; then
    mkdir -p /etc/containers
    if grep -qs '^\[containers\]' "$conf"; then
      sed -i 's/^\[containers\]/[containers]\ndefault_ulimits = []/' "$conf"
    else
      printf '[containers]\ndefault_ulimits = []\n' >>"$conf"
    fi
  fi
fi

cleanup() {
  "${engine[@]}" rm --force "$pg_name" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT

# The base image, where no registry can be pulled from.
if ! "${engine[@]}" image exists debian:12 2>/dev/null && ! "${engine[@]}" image inspect debian:12 >/dev/null 2>&1; then
  if ! "${engine[@]}" pull debian:12 >/dev/null 2>&1; then
    # The machine's own Debian archive (its .list and .sources files only: disabled copies and
    # other vendors' repositories left out), else Debian's.
    mirror=$({ cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources 2>/dev/null || true; } |
             grep -E '^[[:space:]]*(deb |URIs:)' | grep -oE 'https?://[^ ]+/debian/?' | grep -v security | head -n 1 || true)
    mirror=${mirror:-http://deb.debian.org/debian}
    echo "container_test.sh: debootstrap bookworm from $mirror" >&2
    debootstrap --variant=minbase bookworm "$work/rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 ||
      { tail -n 20 "$work/debootstrap.log" >&2; exit 1; }
    tar -C "$work/rootfs" -c . | "${engine[@]}" import - debian:12
    rm -rf "$work/rootfs"
  fi
fi
"${engine[@]}" tag debian:12 debian:12-slim

# Built every run; the engine's layer cache makes that seconds when nothing the binaries are made
# of changed (.dockerignore leaves tests, docs, manifests and the other scripts out of the build
# context, so editing this script or the test does not build again).
start=$(date +%s)
"${engine[@]}" build --network host -f docker/Dockerfile -t "$tag" .
echo "container_test.sh: image $tag built in $(($(date +%s) - start)) s" >&2

# PostgreSQL 15 from Debian in a container of its own, on a free loopback port.
cat >"$work/Containerfile.postgres" <<'EOF'
FROM debian:12
RUN apt-get update && apt-get install -y --no-install-recommends postgresql && rm -rf /var/lib/apt/lists/*
USER postgres
ENV PATH=/usr/lib/postgresql/15/bin:$PATH
CMD set -e; echo "$PGPASSWORD" >/tmp/pw; initdb -D /tmp/pg -U isocorr --auth=scram-sha-256 --pwfile=/tmp/pw >/dev/null; \
    rm /tmp/pw; exec postgres -D /tmp/pg -p "$PGPORT" -c listen_addresses=127.0.0.1 -c unix_socket_directories=/tmp
EOF
"${engine[@]}" build --network host -f "$work/Containerfile.postgres" -t "$pg_tag" "$work"
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
password=$(head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n')
PGPASSWORD=$password PGPORT=$port "${engine[@]}" run -d --name "$pg_name" --network host -e PGPASSWORD -e PGPORT \
  "$pg_tag" >/dev/null
base="postgresql://isocorr:$password@127.0.0.1:$port/postgres"
for _ in $(seq 1 120); do
  psql "$base" -At -c 'SELECT 1' >/dev/null 2>&1 && break
  sleep 0.5
done
psql "$base" -At -c 'SELECT 1' >/dev/null || { "${engine[@]}" logs "$pg_name" >&2; exit 1; }
echo "container_test.sh: PostgreSQL in container $pg_name on port $port" >&2

ISOCORR_TEST_DATABASE=$base python3 tests/server/shared_queue_test.py --engine "${engine[*]}" --image "$tag"
echo "container_test.sh: passed" >&2
