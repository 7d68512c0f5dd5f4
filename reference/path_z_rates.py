#!/usr/bin/env python3
"""False-failure rate of the path tier's global-z caps, measured over many seeds.

    reference/.venv/bin/python reference/path_z_rates.py [--seeds N] [--first-seed S]
        [--csv FILE] [--raycheck PATH] [--analyse-only]

For each `*_path` test of reference/manifest.toml (cornell_box, glass, slide19_path) it renders
the scene as `raycheck regress` does (path, f32, the test's spp, the scene's max_depth, else 8)
with seeds S, S+1, ..., and computes the image-wide z of raycheck's mean against the committed
Mitsuba reference per channel, as regress::global_z does:

    z_c = Σ(a_c − b_c) / √Σ(Var a_c + Var b_c)   over pixels, for c in R, G, B

(Var a from raycheck's own `.var` channels, Var b = mitsuba_path_var.exr). A check fails when
max_c |z_c| exceeds its cap. One line per render and channel goes to the CSV (appended, so runs
can be resumed and merged). Then, per scene, it fits a normal distribution to each channel's z
(mean and sample standard deviation: the reference is one fixed realisation, so the z of renders
against it have a non-zero mean), bounds P(max_c |z_c| > cap) by the sum over channels of the
fitted P(|z_c| > cap) (a union bound: the channels are strongly correlated, so the true rate is
lower), and reports it for several caps, the tightest cap whose bound is < 1e-3 (one false
failure in 1000 runs) and a bootstrap interval of that cap (seeds resampled). It also prints the
old statistic, one z over all three channels with their variances summed, whose spread is
1.4–1.9 rather than 1 because the channels' covariance is left out. f64 renders of the same seed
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
CAPS = [3.0, 3.5, 4.0, 4.5, 5.0]
TARGET_RATE = 1e-3


def global_z(render: Path, scene: str) -> dict:
    """Per-channel z (R, G, B) and the old all-channel statistic ("all")."""
    a = read_exr(render)
    b = read_exr(HERE / "images" / scene / "mitsuba_path.exr")
    vb = read_exr(HERE / "images" / scene / "mitsuba_path_var.exr")
    out, dd, vv = {}, 0.0, 0.0
    for c in "RGB":
        d = float(np.sum(a[c].astype(np.float64) - b[c].astype(np.float64)))
        v = float(np.sum(np.maximum(a[c + ".var"], 0).astype(np.float64)
                         + np.maximum(vb[c], 0).astype(np.float64)))
        out[c] = d / math.sqrt(v)
        dd, vv = dd + d, vv + v
    out["all"] = dd / math.sqrt(vv)
    return out


def rate(cap: float, mu: float, sd: float) -> float:
    """P(|z| > cap) for z ~ N(mu, sd²)."""
    n = NormalDist()
    return n.cdf((-cap - mu) / sd) + 1.0 - n.cdf((cap - mu) / sd)


def fit(zs: list) -> tuple[float, float]:
    mu = sum(zs) / len(zs)
    return mu, math.sqrt(sum((z - mu) ** 2 for z in zs) / (len(zs) - 1))


def union_rate(cap: float, fits: list) -> float:
    """Upper bound of P(max_c |z_c| > cap): the sum of the channels' fitted rates."""
    return sum(rate(cap, mu, sd) for mu, sd in fits)


def tightest_cap(per_channel: list) -> float:
    """The smallest cap whose union bound is < TARGET_RATE (bisection)."""
    fits = [fit(zs) for zs in per_channel]
    lo, hi = 0.0, 50.0
    for _ in range(60):
        mid = (lo + hi) / 2
        if union_rate(mid, fits) >= TARGET_RATE:
            lo = mid
        else:
            hi = mid
    return hi


def analyse(path: Path) -> None:
    rows = defaultdict(dict)  # scene -> seed -> {channel: z}
    with open(path) as f:
        for name, seed, channel, z in csv.reader(f):
            rows[name].setdefault(int(seed), {})[channel] = float(z)
    rng = random.Random(1)
    for name, by_seed in rows.items():
        seeds = sorted(s for s, zs in by_seed.items() if all(c in zs for c in "RGB"))
        per = [[by_seed[s][c] for s in seeds] for c in "RGB"]
        fits = [fit(zs) for zs in per]
        worst = [max(abs(by_seed[s][c]) for c in "RGB") for s in seeds]
        boot = []
        for _ in range(1000):
            pick = [rng.choice(seeds) for _ in seeds]
            boot.append(tightest_cap([[by_seed[s][c] for s in pick] for c in "RGB"]))
        boot.sort()
        print(f"{name}: {len(seeds)} seeds; per channel z mean/sd "
              + ", ".join(f"{c} {mu:+.3f}/{sd:.3f}" for c, (mu, sd) in zip("RGB", fits)))
        old = [by_seed[s]["all"] for s in seeds if "all" in by_seed[s]]
        if len(old) > 1:
            mu, sd = fit(old)
            print(f"  old all-channel statistic: mean {mu:+.3f}, sd {sd:.3f}")
        print("  bound on P(max |z_c| > cap): "
              + ", ".join(f"{c:g}: {union_rate(c, fits):.1e}" for c in CAPS))
        print("  measured max |z_c| > cap:    "
              + ", ".join(f"{c:g}: {sum(w > c for w in worst)}" for c in CAPS))
        print(f"  tightest cap with bound < {TARGET_RATE:g}: {tightest_cap(per):.2f} "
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
                        for c, z in global_z(out, scene).items():
                            f.write(f"{scene},{seed},{c},{z:.6f}\n")
    analyse(args.csv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
