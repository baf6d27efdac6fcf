#!/usr/bin/env bash
# Debian 13 (trixie) in a chroot on a Debian 12 machine, for CI and for developers (as root).
#
#   bash scripts/debian13.sh suite       this checkout's files copied in; install.sh, then the README's test command
#   bash scripts/debian13.sh pypi        the same copy with install.sh --pypi (dolfinx 0.11), then the smoke tests
#   bash scripts/debian13.sh run CMD...  CMD in the Debian install's copy (e.g. a benchmark), from its folder
#   bash scripts/debian13.sh pypi-run CMD...  CMD in the --pypi install's copy
#
# The chroot is made once with debootstrap (minbase, from the machine's own Debian mirror; ~1-7 min) under
# $GRANFLOW_DEBIAN13_ROOT (default /var/cache/granflow/trixie) and reused while it is complete (a marker file
# written last). Each command mounts /proc, /sys and /dev into it and unmounts them when it ends.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
root="${GRANFLOW_DEBIAN13_ROOT:-/var/cache/granflow/trixie}"
marker="$root/.granflow-complete"

if [ "$(id -u)" -ne 0 ]; then
  echo "debian13.sh: needs root (debootstrap, mount, chroot)" >&2
  exit 2
fi

mirror() {
  # the first Debian archive URI this machine's apt uses (deb822 or one-line sources)
  local uri=""
  if compgen -G "/etc/apt/sources.list.d/*.sources" >/dev/null; then
    uri=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/*.sources)
  fi
  if [ -z "$uri" ] && [ -r /etc/apt/sources.list ]; then
    uri=$(awk '$1 == "deb" {print $2; exit}' /etc/apt/sources.list)
  fi
  echo "${uri:-http://deb.debian.org/debian}"
}

build() {
  if [ -e "$marker" ]; then return; fi
  if ! command -v debootstrap >/dev/null; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends debootstrap >/dev/null \
      || { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends debootstrap >/dev/null; }
  fi
  local partial="$root.partial"
  rm -rf "$partial"
  mkdir -p "$(dirname "$root")"
  echo "debian13.sh: debootstrap --variant=minbase trixie $partial $(mirror)"
  debootstrap --variant=minbase trixie "$partial" "$(mirror)" > "$(dirname "$root")/debootstrap.log" 2>&1 \
    || { tail -20 "$(dirname "$root")/debootstrap.log" >&2; exit 1; }
  rm -rf "$root"
  mv "$partial" "$root"
  touch "$marker"
}

mounted=()
unmount_all() {
  local i
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do umount -l "${mounted[$i]}" 2>/dev/null || true; done
}
trap unmount_all EXIT

enter() {
  local d
  for d in proc sys dev dev/pts; do
    mkdir -p "$root/$d"
    if ! mountpoint -q "$root/$d"; then mount --bind "/$d" "$root/$d"; mounted+=("$root/$d"); fi
  done
  # the network and PyPI settings of this machine (its pip configuration and CA bundle)
  cp -L /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
  if [ -e /etc/pip.conf ]; then cp /etc/pip.conf "$root/etc/pip.conf"; fi
  if [ -d /etc/xdg/pip ]; then mkdir -p "$root/etc/xdg/pip" && cp -r /etc/xdg/pip/. "$root/etc/xdg/pip/"; fi
  # the CA bundle beside Debian's (which the chroot's ca-certificates package rewrites); pip is pointed to it
  if [ -e /etc/ssl/certs/ca-certificates.crt ]; then cp /etc/ssl/certs/ca-certificates.crt "$root/etc/granflow-host-ca.crt"; fi
}

copy_checkout() {
  # this checkout's files (tracked and untracked, not ignored) to $root$1; its .venv is kept between runs
  local dest="$root$1"
  mkdir -p "$dest"
  find "$dest" -mindepth 1 -maxdepth 1 ! -name .venv -exec rm -rf {} +
  (cd "$here" && git ls-files -z -co --exclude-standard -- . ':!:.venv' | tar --null -T - -cf -) | tar -C "$dest" -xf -
  # ../shared beside the checkout (the DEM reference data some benchmarks read)
  if [ -d "$here/../shared" ]; then
    rm -rf "$(dirname "$dest")/shared"
    cp -r "$here/../shared" "$(dirname "$dest")/shared"
  fi
}

inside() {
  # inside DIR CMD: CMD in the chroot's DIR, with a clean environment
  local dir="$1"; shift
  chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    LANG=C.UTF-8 OPENBLAS_NUM_THREADS=1 ${CI:+CI=$CI} ${host_ca:+PIP_CERT=$host_ca} bash -c "cd '$dir' && $*"
}

host_ca=""
if [ -e /etc/ssl/certs/ca-certificates.crt ]; then host_ca=/etc/granflow-host-ca.crt; fi
DEBIAN=/opt/granflow-debian13/granflow
PYPI=/opt/granflow-pypi/granflow
# the PyPI stack's smoke tests: a short drum and silo run, the drum on 2 ranks, `granflow mesh`, `check`, fenicsx.py
SMOKE="tests/test_platform.py tests/test_cli_mesh.py tests/test_case_schema.py::test_shipped_case_checks \
tests/test_run_cli.py::test_run_outputs tests/test_run_cli.py::test_serial_and_two_ranks_agree \
tests/test_silo.py::test_balances_close"

command="${1:-suite}"
shift || true
# one use of the chroot at a time (its mounts are undone when a use ends): a second waits for the first
mkdir -p "$(dirname "$root")"
exec 9>"$root.lock"
flock 9
build
enter
case "$command" in
  suite)
    copy_checkout "$DEBIAN"
    inside "$DEBIAN" "bash scripts/install.sh && .venv/bin/python -m pytest -q -p no:cacheprovider $*" ;;
  pypi)
    copy_checkout "$PYPI"
    inside "$PYPI" "bash scripts/install.sh --pypi && .venv/bin/python -m pytest -q -p no:cacheprovider -m 'not slow' $SMOKE $*" ;;
  run)
    copy_checkout "$DEBIAN"
    inside "$DEBIAN" "bash scripts/install.sh >/dev/null && $*" ;;
  pypi-run)
    copy_checkout "$PYPI"
    inside "$PYPI" "bash scripts/install.sh --pypi >/dev/null && $*" ;;
  *)
    echo "debian13.sh: unknown command '$command' (suite, pypi, run, pypi-run)" >&2
    exit 2 ;;
esac
