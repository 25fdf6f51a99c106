#!/usr/bin/env bash
# Starts a throwaway PostgreSQL cluster on a loopback port for the store's tests and prints
# its SQLAlchemy URL on stdout (the only thing printed there), e.g.
#   export THROTTLELAB_TEST_POSTGRES_URL="$(bash scripts/postgres.sh)"
# Installs Debian's postgresql first if it is missing. Idempotent: when the cluster already
# runs it only prints the URL. Settings (environment):
#   THROTTLELAB_PG_DIR   cluster directory   (default /tmp/throttlelab-pg)
#   THROTTLELAB_PG_PORT  loopback port       (default 55432)
# Stop it with: pg_ctl -D "$THROTTLELAB_PG_DIR/data" stop   (as the cluster's owner)
set -euo pipefail

pg_dir="${THROTTLELAB_PG_DIR:-/tmp/throttlelab-pg}"
port="${THROTTLELAB_PG_PORT:-55432}"
db=throttlelab_test
role=throttlelab

find_bindir() {
  local d
  d="$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)"
  if [ -n "$d" ] && [ -x "$d/initdb" ]; then echo "$d"; fi
}

bindir="$(find_bindir)"
if [ -z "$bindir" ]; then
  echo "postgres.sh: installing postgresql" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update >&2 && apt-get install -y postgresql >&2
  bindir="$(find_bindir)"
fi
if [ -z "$bindir" ]; then
  echo "postgres.sh: no initdb found under /usr/lib/postgresql" >&2
  exit 1
fi

# PostgreSQL refuses to run as root: as root, the cluster belongs to the postgres user.
as_owner() {
  if [ "$(id -u)" = 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

mkdir -p "$pg_dir"
if [ "$(id -u)" = 0 ]; then chown postgres: "$pg_dir"; fi
data="$pg_dir/data"

if [ ! -f "$data/PG_VERSION" ]; then
  as_owner "$bindir/initdb" -D "$data" -U "$role" --auth=trust -E UTF8 --no-locale >&2
fi

if ! as_owner "$bindir/pg_ctl" -D "$data" status >/dev/null 2>&1; then
  # A throwaway test database: durability traded for speed.
  as_owner "$bindir/pg_ctl" -D "$data" -l "$pg_dir/server.log" -w -t 30 \
    -o "-p $port -k $pg_dir -c listen_addresses=127.0.0.1 -c fsync=off \
        -c synchronous_commit=off -c full_page_writes=off -c max_connections=100" \
    start >&2
fi

psql_q() { "$bindir/psql" -h 127.0.0.1 -p "$port" -U "$role" -d postgres -Atqc "$1"; }
if [ "$(psql_q "SELECT 1 FROM pg_database WHERE datname = '$db'")" != 1 ]; then
  psql_q "CREATE DATABASE $db" >&2
fi

echo "postgresql+psycopg://$role@127.0.0.1:$port/$db"
