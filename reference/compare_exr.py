#!/usr/bin/env python3
"""Compare the EXR files of two reference folders channel by channel.

    compare_exr.py NEW_DIR COMMITTED_DIR [--files a.exr ...] [--rules regen_tolerance.toml]
                   [--scene-file SCENE.toml] [--report] [--tolerance REL]

Without --rules every value must be bit-identical (or, with --tolerance, within REL relative).
With --rules (what check_regen.sh uses) a file whose scene holds an ISA-dependent shape kind
(read from NEW_DIR/meta.json `shape_kinds`) is compared with the per-channel tolerances of the
rules file; every other file bit for bit. --scene-file enables the tie test for ids (it needs
the scene's triangles). --report prints the per-channel spread (count, f32 ulps, absolute,
P in ulps of t) whether or not the check passes. Exit 0 when everything passes, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from exrio import read_exr  # noqa: E402

ID_CHANNELS = ("mask", "shape", "prim")
RADIANCE = ("R", "G", "B")


# ---------------------------------------------------------------------------------------------
# Measures
# ---------------------------------------------------------------------------------------------


def ulp_distance(a, b) -> np.ndarray:
    """Number of f32 values between a and b (0 for equal values and for +0 / -0): map the
    float32 bit patterns onto a monotone integer line (negatives mirrored below zero)."""
    def line(x):
        bits = np.asarray(x, np.float32).view(np.int32).astype(np.int64)
        return np.where(bits < 0, -(2**31) - bits, bits)
    return np.abs(line(a) - line(b))


def ulp32(x) -> np.ndarray:
    """ulp of |x| in float32, as float64."""
    return np.spacing(np.abs(np.asarray(x, np.float32))).astype(np.float64)


def bit_equal(a, b) -> np.ndarray:
    """Equal bit patterns, or both NaN."""
    a32, b32 = np.asarray(a, np.float32), np.asarray(b, np.float32)
    return (a32.view(np.int32) == b32.view(np.int32)) | (np.isnan(a32) & np.isnan(b32))


def spread(a: dict, b: dict) -> list:
    """Per differing channel: (channel, count, max f32 ulps, max |Δ|, max |ΔP|/ulp(t) or None)."""
    rows = []
    for ch in sorted(a):
        x, y = a[ch], b[ch]
        ne = ~bit_equal(x, y)
        if not ne.any():
            continue
        d = np.abs(x.astype(np.float64) - y.astype(np.float64))
        extra = None
        if ch.startswith("P.") and "t" in a:
            ut = ulp32(np.maximum(np.abs(a["t"]), np.abs(b["t"])))
            extra = float(np.max(np.where(ut > 0, d / np.where(ut > 0, ut, 1), 0)))
        rows.append((ch, int(ne.sum()), int(ulp_distance(x, y).max()), float(d.max()), extra))
    return rows


# ---------------------------------------------------------------------------------------------
# Ties: the ray meets an edge shared by two primitives
# ---------------------------------------------------------------------------------------------


def point_triangle_distance(p, a, b, c) -> float:
    """Euclidean distance from p to triangle abc, float64 (closest point by region: the
    projection when it falls inside, else the nearest of the three edges)."""
    p, a, b, c = (np.asarray(v, np.float64) for v in (p, a, b, c))
    n = np.cross(b - a, c - a)
    nn = float(n @ n)
    if nn == 0.0:
        inside = False
    else:
        # Step 1: barycentric coordinates of the projection of p on the plane.
        q = p - (float((p - a) @ n) / nn) * n
        w0 = float(np.cross(c - b, q - b) @ n)
        w1 = float(np.cross(a - c, q - c) @ n)
        w2 = float(np.cross(b - a, q - a) @ n)
        inside = (w0 >= 0 and w1 >= 0 and w2 >= 0)
    if inside:
        return abs(float((p - a) @ n)) / np.sqrt(nn)

    # Step 2: outside (or degenerate): the nearest point on an edge.
    def seg(u, v):
        e = v - u
        ee = float(e @ e)
        s = 0.0 if ee == 0 else min(1.0, max(0.0, float((p - u) @ e) / ee))
        return float(np.linalg.norm(p - (u + s * e)))
    return min(seg(a, b), seg(b, c), seg(c, a))


class Triangles:
    """The float32 triangles of a scene's mesh-like shapes, as the generator hands them to
    Mitsuba and Embree (to_mitsuba.build)."""

    def __init__(self, scene_file: Path):
        import to_mitsuba as tm
        from scenefmt import load_scene

        scene = load_scene(scene_file)
        with tempfile.TemporaryDirectory(prefix="raycheck_tie_") as tmp:
            _, info = tm.build(scene, Path(tmp))
        self.types = [s["type"] for s in scene.shapes]
        self.shapes = {si["index"]: (si["vertices"], si["faces"]) for si in info["shapes"]
                       if si["kind"] == "mesh"}

    def distance(self, p, shape: int, prim: int) -> float:
        """Distance from p to primitive `prim` of `shape` (for non-`mesh` shapes prim is 0 and
        every triangle of the shape is a candidate); inf for a shape without triangles."""
        if shape not in self.shapes:
            return float("inf")
        v, f = self.shapes[shape]
        faces = [f[prim]] if self.types[shape] == "mesh" and 0 <= prim < len(f) else f
        return min(point_triangle_distance(p, *v[tri]) for tri in faces)


# ---------------------------------------------------------------------------------------------
# The rules of regen_tolerance.toml
# ---------------------------------------------------------------------------------------------


def within(rules: dict, ch: str, x, y, t_a, t_b, ref_max: float) -> np.ndarray:
    """Per pixel: is the difference of channel ch within its tolerance?"""
    x64, y64 = x.astype(np.float64), y.astype(np.float64)
    d = np.abs(x64 - y64)
    if ch == "t":
        lim = rules["t"]["ulps"] * ulp32(np.maximum(np.abs(x64), np.abs(y64)))
    elif ch.startswith("P."):
        ut = ulp32(np.maximum(np.abs(t_a), np.abs(t_b)))
        lim = (rules["P"]["t_ulps"] * ut
               + rules["P"]["ulps"] * ulp32(np.maximum(np.abs(x64), np.abs(y64))))
    elif ch.startswith("N."):
        lim = np.full(d.shape, rules["N"]["abs"])
    elif ch in RADIANCE:
        lim = np.full(d.shape, rules["radiance"]["rel_of_max"] * ref_max)
    else:
        raise KeyError(ch)
    return (d <= lim) | bit_equal(x, y)


def compare_tolerant(name, a, b, rules, tris, aov_a, aov_b) -> tuple[int, list]:
    """Differences beyond the rules in one ISA-dependent file: (count, messages)."""
    msgs, bad_total = [], 0
    t_a = a.get("t", aov_a.get("t") if aov_a else None)
    t_b = b.get("t", aov_b.get("t") if aov_b else None)

    # Step 1: ids, and which pixels are ties.
    id_diff = np.zeros(next(iter(a.values())).shape, bool)
    for ch in ID_CHANNELS:
        if ch in a:
            id_diff |= ~bit_equal(a[ch], b[ch])
    tie = np.zeros_like(id_diff)
    if id_diff.any() and rules["ids"].get("ties") and tris is not None:
        P_a = aov_a if aov_a and "P.X" in aov_a else None
        P_b = aov_b if aov_b and "P.X" in aov_b else None
        for y, x in zip(*np.nonzero(id_diff)):
            if P_a is None or P_b is None or a["mask"][y, x] != 1 or b["mask"][y, x] != 1:
                continue  # a hit against a miss is never a tie
            pa = np.array([P_a[c][y, x] for c in ("P.X", "P.Y", "P.Z")], np.float64)
            pb = np.array([P_b[c][y, x] for c in ("P.X", "P.Y", "P.Z")], np.float64)
            # The P tolerance of this pixel, taken as a distance bound for the tie.
            ut = float(ulp32(max(abs(t_a[y, x]), abs(t_b[y, x]))))
            tol = rules["P"]["t_ulps"] * ut + rules["P"]["ulps"] * float(
                ulp32(max(np.abs(pa).max(), np.abs(pb).max())))
            same_t = abs(float(t_a[y, x]) - float(t_b[y, x])) <= rules["t"]["ulps"] * ut
            on_both = all(
                tris.distance(p, int(s[y, x]), int(pr[y, x])) <= tol
                for p in (pa, pb) for s, pr in ((a["shape"], a["prim"]), (b["shape"], b["prim"])))
            tie[y, x] = same_t and np.all(np.abs(pa - pb) <= tol) and on_both
    bad_ids = id_diff & ~tie
    if bad_ids.any():
        bad_total += int(bad_ids.sum())
        msgs.append(f"ids differ at {int(bad_ids.sum())} pixels that are not ties "
                    f"(first at row, col {tuple(int(v) for v in np.argwhere(bad_ids)[0])})")

    # Step 2: values, except N at ties (the other face's normal).
    for ch in sorted(a):
        if ch in ID_CHANNELS:
            continue
        ref_max = float(np.max(np.abs(b[ch]))) if ch in RADIANCE else 0.0
        ok = within(rules, ch, a[ch], b[ch], t_a, t_b, ref_max)
        if ch.startswith("N."):
            ok |= tie
        nbad = int((~ok).sum())
        if nbad:
            bad_total += nbad
            msgs.append(f"{ch}: {nbad} values beyond tolerance")
    if tie.any():
        msgs.append(f"{int(tie.sum())} tie pixel(s) accepted")
    return bad_total, msgs


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("new", type=Path)
    ap.add_argument("committed", type=Path)
    ap.add_argument("--files", nargs="+", default=None)
    ap.add_argument("--tolerance", type=float, default=0.0,
                    help="relative tolerance for every value (ignored with --rules)")
    ap.add_argument("--rules", type=Path, default=None)
    ap.add_argument("--scene-file", type=Path, default=None)
    ap.add_argument("--report", action="store_true")
    args = ap.parse_args()

    rules, dependent = None, False
    if args.rules:
        try:
            rules = tomllib.loads(args.rules.read_text())
        except (OSError, tomllib.TOMLDecodeError) as e:
            print(f"error: {args.rules}: {e}", file=sys.stderr)
            return 2
        meta = args.new / "meta.json"
        try:
            kinds = set(json.loads(meta.read_text())["shape_kinds"])
        except (OSError, KeyError, json.JSONDecodeError) as e:
            print(f"error: {meta}: no `shape_kinds` ({e})", file=sys.stderr)
            return 2
        dependent = bool(kinds & set(rules["isa_dependent_kinds"]))
    dependent_files = set(rules.get("isa_dependent_files", [])) if rules else set()
    tris = Triangles(args.scene_file) if (dependent and args.scene_file) else None

    files = args.files or sorted(p.name for p in args.new.glob("*.exr"))
    aov_a = aov_b = None
    if dependent and (args.new / "mitsuba_aov.exr").exists() and (
            args.committed / "mitsuba_aov.exr").exists():
        aov_a, aov_b = read_exr(args.new / "mitsuba_aov.exr"), read_exr(
            args.committed / "mitsuba_aov.exr")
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
        if any(a[ch].shape != b[ch].shape for ch in a):
            print(f"MISMATCH {name}: image size {next(iter(a.values())).shape} vs "
                  f"{next(iter(b.values())).shape}")
            ok = False
            continue
        rows = spread(a, b)
        if rules is not None and (dependent or name in dependent_files):
            nbad, msgs = compare_tolerant(name, a, b, rules, tris, aov_a, aov_b)
            mode = "within the cross-CPU tolerance"
        elif rules is not None or args.tolerance == 0:
            nbad = sum(r[1] for r in rows)
            msgs, mode = [], "bit-identical"
        else:
            nbad = 0
            for ch in a:
                x, y = a[ch].astype(np.float64), b[ch].astype(np.float64)
                lim = args.tolerance * np.maximum(np.abs(x), np.abs(y))
                nbad += int(np.count_nonzero(~((np.abs(x - y) <= lim) | bit_equal(x, y))))
            msgs, mode = [], f"within relative {args.tolerance:g}"
        ok &= nbad == 0
        status = "ok" if nbad == 0 else "MISMATCH"
        ndiff = sum(r[1] for r in rows)
        print(f"{status} {name}: {mode}: {nbad} failing of {ndiff} differing values"
              + ("; " + "; ".join(msgs) if msgs else ""))
        if args.report or nbad:
            for ch, n, ulps, ad, ptu in rows:
                print(f"    {ch:6s} {n:6d} differ, max {ulps} f32 ulps, max |d| {ad:.3g}"
                      + (f", max |dP|/ulp(t) {ptu:.2f}" if ptu is not None else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
