#!/usr/bin/env bash
# A throwaway PostgreSQL cluster for tests and benchmarks (Debian's postgresql server):
#
#   scripts/postgres.sh start DIR   # initdb + pg_ctl start in DIR; prints the URI alone on a line
#   scripts/postgres.sh stop DIR    # stops it (DIR stays; remove it yourself)
#
# The cluster listens on 127.0.0.1 at a free port (and on a socket in DIR only), has one role
# `isocorr` with a random password (scram-sha-256 over TCP) owning the database `isocorr`; the URI
# is postgresql://isocorr:PASSWORD@127.0.0.1:PORT/isocorr, also kept in DIR/uri (mode 600). Run as
# root, the server runs as the `postgres` user (PostgreSQL refuses root). Exit 2 when no
# PostgreSQL server is installed (scripts/setup.sh installs it), 1 when it does not start (the
# server's log is DIR/server.log).
set -euo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 64; }
[ $# -eq 2 ] || usage
command=$1
dir=$2

bin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
if [ -z "$bin" ] || [ ! -x "$bin/initdb" ]; then
  echo "postgres.sh: no PostgreSQL server in /usr/lib/postgresql/*/bin (apt-get install postgresql)" >&2
  exit 2
fi

# Commands of the server run as `postgres` when we are root, else as ourselves.
as_owner() {
  if [ "$(id -u)" -eq 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'
}

case "$command" in
  start)
    mkdir -p "$dir"
    dir=$(cd "$dir" && pwd)
    if [ -f "$dir/data/postmaster.pid" ]; then
      echo "postgres.sh: a cluster already runs in $dir (stop it first)" >&2
      exit 1
    fi
    rm -rf "$dir/data"
    password=$(python3 -c 'import secrets; print(secrets.token_hex(16))')
    umask 077
    printf '%s\n' "$password" > "$dir/password"
    if [ "$(id -u)" -eq 0 ]; then
      chown postgres "$dir" "$dir/password"
      # The server must reach DIR: every parent directory needs search permission for it.
      if ! runuser -u postgres -- test -x "$dir"; then
        echo "postgres.sh: user postgres cannot reach $dir (a parent directory is not searchable); use a directory under /tmp" >&2
        exit 1
      fi
    fi
    as_owner "$bin/initdb" -D "$dir/data" -U isocorr --pwfile="$dir/password" --auth-local=trust \
      --auth-host=scram-sha-256 -E UTF8 --no-instructions > "$dir/initdb.log" 2>&1 ||
      { cat "$dir/initdb.log" >&2; exit 1; }
    started=""
    for attempt in 1 2 3 4 5; do
      port=$(free_port)
      if as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
           -o "-p $port -k $dir -c listen_addresses=127.0.0.1" start > /dev/null 2>&1; then
        started=$port
        break
      fi
    done
    if [ -z "$started" ]; then
      echo "postgres.sh: the server did not start; its log:" >&2
      tail -n 20 "$dir/server.log" >&2 || true
      exit 1
    fi
    as_owner "$bin/createdb" -h "$dir" -p "$started" -U isocorr isocorr
    uri="postgresql://isocorr:${password}@127.0.0.1:${started}/isocorr"
    printf '%s\n' "$uri" > "$dir/uri"  # mode 600 (umask), readable by whoever started it
    echo "$uri"
    ;;
  stop)
    if [ ! -d "$dir/data" ]; then
      echo "postgres.sh: no cluster in $dir" >&2
      exit 1
    fi
    as_owner "$bin/pg_ctl" -D "$dir/data" -m fast -w stop > /dev/null
    ;;
  *)
    usage
    ;;
esac
