#!/usr/bin/env bash
# Installs everything `make test` and `make demo` need on a fresh Debian
# machine: libclang-dev for fmi-sys's bindgen, valgrind and libtbb12 for the
# robustness suite and ecospy, and a Python venv with the masters and
# checkers from tests/requirements.txt. Safe to run again: it
# skips what is already there.
set -euo pipefail
cd "$(dirname "$0")/../.."

# Debian packages: libclang-dev for bindgen in fmi-sys; valgrind for the
# memory checks and libtbb12 for ecospy's co-simulation engine; chromium and
# chromium-driver for the docs site's browser test (tests/packaging drives
# /usr/bin/chromium through /usr/bin/chromedriver). With --build-only, only
# what building the Rust crates needs (libclang-dev), and no venv.
build_only=false
[ "${1:-}" = "--build-only" ] && build_only=true
packages=(libclang-dev valgrind libtbb12 chromium chromium-driver)
$build_only && packages=(libclang-dev)
missing=()
for pkg in "${packages[@]}"; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "install-deps: installing ${missing[*]} through apt"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null 2>&1; then
    echo "install-deps: cargo not found; install the Rust toolchain first" >&2
    exit 1
fi

$build_only && exit 0

stamp=.venv/.requirements-installed
if [ ! -x .venv/bin/python ] || ! cmp -s tests/requirements.txt "$stamp"; then
    echo "install-deps: creating .venv with tests/requirements.txt"
    python3 -m venv .venv
    .venv/bin/pip install -q --disable-pip-version-check -r tests/requirements.txt
    cp tests/requirements.txt "$stamp"
fi
