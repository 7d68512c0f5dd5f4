#!/bin/sh
# Installs what a fresh Debian machine (as root) lacks for building and testing raycheck:
# m4 (needed by rug's bundled GMP/MPFR build), a C toolchain, and Python's venv module (for the
# pinned reference generator under reference/). Idempotent, and quiet when all is present.
set -eu

need=""
command -v m4 >/dev/null 2>&1 || need="$need m4"
command -v cc >/dev/null 2>&1 || need="$need build-essential"
command -v make >/dev/null 2>&1 || need="$need make"
command -v python3 >/dev/null 2>&1 || need="$need python3"
if ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    need="$need python3-venv"
fi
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
