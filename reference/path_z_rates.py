#!/usr/bin/env python3
"""False-failure rate of the path tier's global-z caps, measured over many seeds.

    reference/.venv/bin/python reference/path_z_rates.py [--seeds N] [--first-seed S]
        [--csv FILE] [--raycheck PATH] [--analyse-only]

For each `*_path` test of reference/manifest.toml (cornell_box, glass, slide19_path) it renders
the scene as `raycheck regress` does (path, f32, the test's spp, the scene's max_depth, else 8)
with seeds S, S+1, ..., and computes the image-wide z of raycheck's mean against the committed
Mitsuba reference, as regress::global_z does:

    z = Σ(a − b) / √Σ(Var a + Var b)   over pixels and R, G, B

(Var a from raycheck's own `.var` channels, Var b = mitsuba_path_var.exr). One line per render
goes to the CSV (appended, so runs can be resumed and merged). Then, per scene, it fits a normal
distribution to the measured z (mean and sample standard deviation: the reference is one fixed
realisation, so the z of renders against it have a non-zero mean; their spread is not 1 either),
and reports P(|z| > cap) under the fit for several caps, the tightest cap with P < 1e-3 (one
false failure in 1000 runs) and a bootstrap interval of that cap. f64 renders of the same seed
give the same z to ±0.01 (same random numbers), so a run's two precisions count as one trial.
"""

from __future__ import annotations

import argparse
import csv
import math
import random
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path
from statistics import NormalDist

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from exrio import read_exr  # noqa: E402

# scene, max_depth as regress resolves it (the scene's [render] max_depth), spp of the test.
TESTS = [("cornell_box", 8, 256), ("glass", 12, 256), ("slide19_path", 8, 256)]
CAPS = [3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5]
TARGET_RATE = 1e-3


def global_z(render: Path, scene: str) -> float:
    a = read_exr(render)
    b = read_exr(HERE / "images" / scene / "mitsuba_path.exr")
    vb = read_exr(HERE / "images" / scene / "mitsuba_path_var.exr")
    d = v = 0.0
    for c in "RGB":
        d += float(np.sum(a[c].astype(np.float64) - b[c].astype(np.float64)))
        v += float(np.sum(np.maximum(a[c + ".var"], 0).astype(np.float64)
                          + np.maximum(vb[c], 0).astype(np.float64)))
    return d / math.sqrt(v)


def rate(cap: float, mu: float, sd: float) -> float:
    """P(|z| > cap) for z ~ N(mu, sd²)."""
    n = NormalDist()
    return n.cdf((-cap - mu) / sd) + 1.0 - n.cdf((cap - mu) / sd)


def fit(zs: list) -> tuple[float, float]:
    mu = sum(zs) / len(zs)
    return mu, math.sqrt(sum((z - mu) ** 2 for z in zs) / (len(zs) - 1))


def tightest_cap(zs: list) -> float:
    """The smallest cap with fitted P(|z| > cap) < TARGET_RATE (bisection)."""
    mu, sd = fit(zs)
    lo, hi = 0.0, 50.0
    for _ in range(60):
        mid = (lo + hi) / 2
        if rate(mid, mu, sd) >= TARGET_RATE:
            lo = mid
        else:
            hi = mid
    return hi


def analyse(path: Path) -> None:
    rows = defaultdict(list)
    with open(path) as f:
        for name, _seed, z in csv.reader(f):
            rows[name].append(float(z))
    rng = random.Random(1)
    for name, zs in rows.items():
        mu, sd = fit(zs)
        boot = sorted(tightest_cap([rng.choice(zs) for _ in zs]) for _ in range(1000))
        print(f"{name}: {len(zs)} seeds, z mean {mu:+.3f}, sd {sd:.3f}, "
              f"range [{min(zs):+.2f}, {max(zs):+.2f}]")
        print("  fitted P(|z| > cap): " + ", ".join(f"{c:g}: {rate(c, mu, sd):.1e}" for c in CAPS))
        print("  measured |z| > cap:  " + ", ".join(f"{c:g}: {sum(abs(z) > c for z in zs)}"
                                                   for c in CAPS))
        print(f"  tightest cap with P < {TARGET_RATE:g}: {tightest_cap(zs):.2f} "
              f"(bootstrap 5–95 %: {boot[50]:.2f} – {boot[950]:.2f})")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--first-seed", type=int, default=2000)
    ap.add_argument("--csv", type=Path, default=Path("path_z.csv"))
    ap.add_argument("--raycheck", type=Path, default=HERE.parent / "target/release/raycheck")
    ap.add_argument("--analyse-only", action="store_true")
    args = ap.parse_args()
    if not args.analyse_only:
        with tempfile.TemporaryDirectory() as tmp:
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                for scene, depth, spp in TESTS:
                    out = Path(tmp) / f"{scene}.exr"
                    subprocess.run([str(args.raycheck), "render", str(HERE / "scenes" / f"{scene}.toml"),
                                    "--integrator", "path", "--spp", str(spp), "--seed", str(seed),
                                    "--precision", "f32", "--max-depth", str(depth), "-o", str(out)],
                                   check=True, stdout=subprocess.DEVNULL)
                    with open(args.csv, "a") as f:
                        f.write(f"{scene},{seed},{global_z(out, scene):.6f}\n")
    analyse(args.csv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
