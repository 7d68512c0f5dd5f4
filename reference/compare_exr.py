#!/usr/bin/env python3
"""Compare the EXR files of two reference folders channel by channel.

    compare_exr.py NEW_DIR COMMITTED_DIR [--files a.exr b.exr ...] [--tolerance REL]

Exit 0 when every listed file exists in both folders with the same channels and the values are
bit-identical (or, with --tolerance, |a - b| <= REL * max(|a|, |b|)); exit 1 otherwise.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from exrio import read_exr  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("new", type=Path)
    ap.add_argument("committed", type=Path)
    ap.add_argument("--files", nargs="+", default=None)
    ap.add_argument("--tolerance", type=float, default=0.0)
    args = ap.parse_args()

    files = args.files or sorted(p.name for p in args.new.glob("*.exr"))
    ok = True
    for name in files:
        a_path, b_path = args.new / name, args.committed / name
        if not b_path.exists() or not a_path.exists():
            print(f"MISMATCH {name}: missing in {'committed' if not b_path.exists() else 'new'}")
            ok = False
            continue
        a, b = read_exr(a_path), read_exr(b_path)
        if sorted(a) != sorted(b):
            print(f"MISMATCH {name}: channels {sorted(a)} vs {sorted(b)}")
            ok = False
            continue
        worst, nbad = 0.0, 0
        for ch in a:
            x, y = a[ch].astype(np.float64), b[ch].astype(np.float64)
            if x.shape != y.shape:
                print(f"MISMATCH {name}:{ch}: shape {x.shape} vs {y.shape}")
                ok = False
                continue
            diff = np.abs(x - y)
            lim = args.tolerance * np.maximum(np.abs(x), np.abs(y))
            bad = ~((diff <= lim) | (np.isnan(x) & np.isnan(y)))
            nbad += int(np.count_nonzero(bad))
            rel = diff / np.maximum(np.maximum(np.abs(x), np.abs(y)), 1e-30)
            worst = max(worst, float(np.nanmax(rel, initial=0.0)))
        status = "ok" if nbad == 0 else "MISMATCH"
        ok &= nbad == 0
        print(f"{status} {name}: {nbad} differing values, max relative difference {worst:.2e}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
