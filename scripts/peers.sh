#!/bin/sh
# raycheck and its peers side by side in one run (reference/peers.py): sets up what it needs, then
# prints the one JSON document on stdout (or writes it with --out FILE); progress on stderr.
#
#   scripts/peers.sh [--out FILE] [--quick] [--repeats N] [--only SECTIONS] [...]
#
# Set-up: system packages (scripts/setup.sh), the pinned venv (reference/setup_venv.sh), the
# release binary and the three examples the run uses, and Debian's libllvm19 for Mitsuba's
# llvm_ad_rgb variant when it is missing (apt-get, as root; otherwise peers.py records that
# variant as null with the reason).
set -eu
cd "$(dirname "$0")/.."
./scripts/setup.sh >&2
reference/setup_venv.sh >&2
if [ ! -e /usr/lib/x86_64-linux-gnu/libLLVM-19.so ] && [ -z "${DRJIT_LIBLLVM_PATH:-}" ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "peers.sh: installing libllvm19 (for llvm_ad_rgb)" >&2
        export DEBIAN_FRONTEND=noninteractive
        apt-get install -y -qq libllvm19 >&2 || { apt-get update -qq >&2 && apt-get install -y -qq libllvm19 >&2; } ||
            echo "peers.sh: libllvm19 not installed; llvm_ad_rgb will be null" >&2
    else
        echo "peers.sh: libllvm19 missing and not root; llvm_ad_rgb will be null" >&2
    fi
fi
# Two builds: the binary alone (as users get it), then the examples (which enable the test kit).
nice cargo build --release --quiet >&2
nice cargo build --release --quiet --example peer_rays --example export_watertight --example make_mesh >&2
exec reference/.venv/bin/python reference/peers.py "$@"
