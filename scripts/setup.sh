#!/bin/sh
# Installs what a fresh Debian machine (as root) lacks for building raycheck:
# m4 (needed by rug's bundled GMP/MPFR build) and a C toolchain. Idempotent and quiet when
# everything is present already.
set -eu

need=""
command -v m4 >/dev/null 2>&1 || need="$need m4"
command -v cc >/dev/null 2>&1 || need="$need build-essential"
command -v make >/dev/null 2>&1 || need="$need make"
if [ -n "$need" ]; then
    echo "setup: installing$need" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # shellcheck disable=SC2086
    apt-get install -y -qq $need >/dev/null
fi
if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found; install the Rust toolchain (rustup) first" >&2
    exit 1
fi
