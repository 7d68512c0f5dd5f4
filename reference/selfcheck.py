#!/usr/bin/env python3
"""Sanity checks of the generated references; exits 1 when any check fails.

    reference/.venv/bin/python reference/selfcheck.py [--scene NAME ...] [--out DIR] [--quick]

Per scene it checks what exists in OUT/NAME/:
  aov     conventions on misses (shape = prim = -1, t = P = N = 0); t = |P - camera origin|;
          unit normals facing the camera; each hit point lies on the surface of the shape it is
          attributed to, with that shape's normal (plane normal, sphere radius, quadric residual,
          triangle plane); and an independent float64 ray cast (raycast64.py) of our own camera
          model and scene description agrees on mask, shape, prim and t.
  embree  the same conventions, and agreement with Mitsuba's aov (mask, shape, prim, t, N).
  direct  every pixel against a float64 evaluation of albedo/pi * I cos(theta) / r^2 with
          shadow rays (point and directional lights, diffuse surfaces; 0 on mirror and glass),
          and one pixel of sphere_plane_point printed with its hand computation.
  path    finite, non-negative; var * spp == sample_var; lamp pixels >= their radiance; and a
          fresh 1024-spp Mitsuba render with other seeds passes the per-pixel Z-test against
          the reference (Sidak-corrected, as Mitsuba's test_renders.py) -- this validates the
          variance image.
  camera  reference/camera/mitsuba_rays.json: unit directions, origin + near_t * d = Mitsuba's
          ray origin, and agreement with our float64 pinhole.
  meta    meta.json has the required keys.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import raycast64 as rc  # noqa: E402
from exrio import read_exr  # noqa: E402
from scenefmt import load_scene  # noqa: E402

EPS32 = 2.0 ** -24  # float32 unit roundoff


class Checker:
    def __init__(self):
        self.failures = []
        self.count = 0

    def check(self, ok: bool, what: str, detail: str = ""):
        self.count += 1
        tag = "ok  " if ok else "FAIL"
        print(f"  {tag} {what}" + (f" ({detail})" if detail else ""))
        if not ok:
            self.failures.append(what)


def vec(ch, p):
    return np.stack([ch[p + ".X"], ch[p + ".Y"], ch[p + ".Z"]], axis=-1).astype(np.float64)


# ---------------------------------------------------------------------------------------------
# Tier 1
# ---------------------------------------------------------------------------------------------


def check_conventions(c: Checker, label: str, ch: dict, nshapes: int, extra=("P",)):
    m = ch["mask"] > 0
    c.check(set(np.unique(ch["mask"]).tolist()) <= {0.0, 1.0}, f"{label}: mask is 0/1")
    miss = ~m
    zeros = [ch["t"][miss]] + [vec(ch, p)[miss] for p in extra if p + ".X" in ch]
    zeros.append(vec(ch, "N")[miss])
    c.check(all(np.all(z == 0) for z in zeros), f"{label}: misses have t = P = N = 0")
    c.check(np.all(ch["shape"][miss] == -1) and np.all(ch["prim"][miss] == -1),
            f"{label}: misses have shape = prim = -1")
    sh = ch["shape"][m]
    c.check(np.all((sh >= 0) & (sh < nshapes) & (sh == np.round(sh))),
            f"{label}: shape indices in 0..{nshapes - 1}")
    c.check(np.all(ch["t"][m] > 0), f"{label}: t > 0 on hits")
    nlen = np.linalg.norm(vec(ch, "N")[m], axis=-1)
    c.check(np.all(np.abs(nlen - 1) < 1e-5), f"{label}: unit normals on hits",
            f"max ||N|-1| = {np.max(np.abs(nlen - 1), initial=0):.1e}")


def check_aov(c: Checker, scene, ch: dict):
    cam = scene.camera
    m = ch["mask"] > 0
    check_conventions(c, "aov", ch, len(scene.shapes))
    o32 = np.asarray(cam["origin"], np.float32).astype(np.float64)  # Mitsuba's camera origin
    P, N, t = vec(ch, "P"), vec(ch, "N"), ch["t"].astype(np.float64)
    shape, prim = ch["shape"].astype(int), ch["prim"].astype(int)

    # t is the distance from the camera origin (near clip added back). Tolerance: relative
    # float32 error of t plus the rounding of P's coordinates (large far from the origin).
    dist = np.linalg.norm(P - o32, axis=-1)
    mag = np.maximum(np.max(np.abs(P), axis=-1), np.max(np.abs(o32)))
    err = np.abs(t - dist)
    tol = 2e-6 * t + 4 * EPS32 * mag
    rel = (err / np.maximum(t, 1e-30))[m]
    c.check(bool(np.all(err[m] <= tol[m])), "aov: t == |P - camera origin|",
            f"relative: median {np.median(rel):.1e}, max {rel.max():.1e}; a missed near clip "
            "would show ~1e-3")

    # Primary hits face the camera (our scenes are built so; Mitsuba's diffuse is one-sided).
    dvec = (P - o32) / np.maximum(dist, 1e-30)[..., None]
    cosv = np.einsum("hwk,hwk->hw", N, dvec)
    back = m & (cosv > 1e-4)
    open_surface = np.isin(shape, [i for i, s in enumerate(scene.shapes) if s["type"] == "quadric"])
    c.check(not (back & ~open_surface).any(),
            "aov: every primary hit is front-facing (N . d < 0), except inside open quadrics",
            f"{np.count_nonzero(back & ~open_surface)} back-facing; "
            f"{np.count_nonzero(back & open_surface)} inside open quadrics")

    # Each hit lies on the shape it is attributed to, with that shape's normal.
    worst_res, worst_n = 0.0, 0.0
    for i, s in enumerate(scene.shapes):
        sel = m & (shape == i)
        if not sel.any():
            continue
        Pi, Ni = P[sel], N[sel]
        scale = 1 + np.max(np.abs(Pi), axis=-1)
        ty = s["type"]
        if ty in ("plane", "disc"):
            n = rc.unit(s["normal"])
            base = np.asarray(s["point"] if ty == "plane" else s["center"])
            res = np.abs((Pi - base) @ n)
            nerr = np.linalg.norm(Ni - n, axis=-1)
        elif ty == "sphere":
            cen = np.asarray(s["center"])
            res = np.abs(np.linalg.norm(Pi - cen, axis=-1) - s["radius"])
            nerr = np.linalg.norm(Ni - rc.unit(Pi - cen), axis=-1)
        elif ty == "quadric":
            q = s["coefficients"]
            g = rc.quadric_grad(q, Pi)
            res = np.abs(rc.quadric_eval(q, Pi)) / np.linalg.norm(g, axis=-1)
            nerr = np.linalg.norm(Ni - rc.unit(g), axis=-1)
            lo, hi = np.asarray(s["bounds"]["min"]), np.asarray(s["bounds"]["max"])
            inb = np.all((Pi >= lo - 1e-5 * scale[:, None]) & (Pi <= hi + 1e-5 * scale[:, None]),
                         axis=1)
            c.check(bool(inb.all()), f"aov: quadric shape {i} hits inside its bounds")
        elif ty == "box":
            lo, hi = np.asarray(s["min"]), np.asarray(s["max"])
            res = np.min(np.concatenate([np.abs(Pi - lo), np.abs(Pi - hi)], axis=1), axis=1)
            nerr = np.array([np.linalg.norm(Ni[k] - rc.normal_at(scene, i, 0, Pi[k]))
                             for k in range(len(Pi))])
        else:  # triangle, mesh: the hit's prim triangle
            if ty == "triangle":
                V = np.asarray(s["vertices"], float)[None]
                pr = np.zeros(len(Pi), int)
            else:
                msh = scene.meshes[i]
                V = np.asarray(msh.vertices)[np.asarray(msh.faces)]
                pr = prim[sel]
                c.check(bool(np.all((pr >= 0) & (pr < len(V)))), f"aov: mesh {i} prim in range")
            tri = V[pr]
            n = rc.unit(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
            res = np.abs(np.einsum("ik,ik->i", Pi - tri[:, 0], n))
            nerr = np.linalg.norm(Ni - n, axis=-1)
        res = res / scale
        worst_res, worst_n = max(worst_res, res.max()), max(worst_n, nerr.max())
        c.check(bool(res.max() < 1e-5 and nerr.max() < 1e-4),
                f"aov: shape {i} ({ty}): hit points on the surface, normals match",
                f"max residual/scale {res.max():.1e}, max |N - n| {nerr.max():.1e}")
        if ty != "mesh":
            c.check(bool(np.all(prim[sel] == 0)), f"aov: shape {i} ({ty}) has prim 0")

    # Independent float64 ray cast of our own camera model and scene description.
    o, D = rc.camera_rays(cam)
    h, w = D.shape[:2]
    t64, s64, p64 = (a.reshape(h, w) for a in
                     rc.intersect_all(scene, np.repeat(o[None], h * w, 0), D.reshape(-1, 3)))
    m64 = np.isfinite(t64)
    both = m & m64
    mask_bad = np.count_nonzero(m != m64)
    c.check(mask_bad <= max(2, 0.001 * m.size), "aov: hit mask == float64 ray cast",
            f"{mask_bad} of {m.size} pixels differ (rays exactly through shared edges)")
    trel = np.abs(t64 - t) / np.where(m64, t64, 1)
    tie = trel < 1e-5  # a different shape at the same t: a shared edge
    shape_bad = np.count_nonzero(both & (s64 != shape) & ~tie)
    ties = np.count_nonzero(both & (s64 != shape) & tie)
    c.check(shape_bad <= max(2, 0.001 * m.size), "aov: shape index == float64 ray cast",
            f"{shape_bad} differ, {ties} ties on shared edges")
    same = both & (s64 == shape)
    prim_bad = np.count_nonzero(same & (p64 != prim))
    c.check(prim_bad <= max(2, 0.001 * m.size), "aov: prim == float64 ray cast",
            f"{prim_bad} differ")
    tr = trel[same]
    c.check(bool(np.median(tr) < 1e-6 and np.quantile(tr, 0.999) < 1e-4),
            "aov: t == float64 ray cast", f"relative: median {np.median(tr):.1e}, "
            f"p99.9 {np.quantile(tr, 0.999):.1e}, max {tr.max():.1e}")
    return {"t64": t64, "s64": s64, "p64": p64, "o": o, "D": D}


def check_embree(c: Checker, scene, e: dict, a: dict):
    check_conventions(c, "embree", e, len(scene.shapes), extra=())
    ma, me = a["mask"] > 0, e["mask"] > 0
    bad = np.count_nonzero(ma != me)
    c.check(bad <= max(2, 0.001 * ma.size), "embree: mask == Mitsuba aov", f"{bad} differ")
    both = ma & me
    sb = np.count_nonzero(both & ((a["shape"] != e["shape"]) | (a["prim"] != e["prim"])))
    c.check(sb <= max(2, 0.001 * ma.size), "embree: shape and prim == Mitsuba aov",
            f"{sb} differ")
    tr = np.abs(e["t"].astype(float) - a["t"])[both] / a["t"][both]
    c.check(bool(np.median(tr) < 1e-6 and np.quantile(tr, 0.999) < 1e-4),
            "embree: t == Mitsuba aov", f"relative: median {np.median(tr):.1e}, max {tr.max():.1e}")
    dots = np.einsum("hwk,hwk->hw", vec(e, "N"), vec(a, "N"))[both]
    c.check(bool(dots.min() > 1 - 1e-6), "embree: N == Mitsuba's geo_normal (same sign)",
            f"min dot {dots.min():.8f}")


# ---------------------------------------------------------------------------------------------
# Tier 2
# ---------------------------------------------------------------------------------------------


def direct_f64(scene, cast):
    """Radiance at each pixel from point/directional lights on diffuse surfaces (float64)."""
    t64, s64, p64, o, D = cast["t64"], cast["s64"], cast["p64"], cast["o"], cast["D"]
    h, w = t64.shape
    L = np.zeros((h, w, 3))
    vis_all = np.ones((h, w), bool)
    hit = np.isfinite(t64)
    ys, xs = np.nonzero(hit)
    P = o + t64[ys, xs, None] * D[ys, xs]
    N = np.array([rc.normal_at(scene, s64[y, x], p64[y, x], P[k])
                  for k, (y, x) in enumerate(zip(ys, xs))])
    alb = np.array([scene.materials[scene.shapes[s64[y, x]]["material"]].get("albedo", [0, 0, 0])
                    if scene.materials[scene.shapes[s64[y, x]]["material"]]["type"] == "diffuse"
                    else [0, 0, 0] for y, x in zip(ys, xs)])
    scale = 1 + np.max(np.abs(P), axis=1)
    for l in scene.lights:
        if l["type"] == "point":
            to_l = np.asarray(l["position"]) - P
            r = np.linalg.norm(to_l, axis=1)
            wi = to_l / r[:, None]
            E = np.asarray(l["intensity"])[None] / (r * r)[:, None]
            tmax = r * (1 - 1e-7)
        else:
            wi = np.repeat(-rc.unit(l["direction"])[None], len(P), 0)
            E = np.repeat(np.asarray(l["irradiance"])[None], len(P), 0)
            tmax = np.full(len(P), np.inf)
        cos = np.einsum("ik,ik->i", N, wi)
        # shadow ray, offset along the normal by a scale-relative epsilon
        O2 = P + N * (1e-7 * scale)[:, None]
        ts, _, _ = rc.intersect_all(scene, O2, wi, tmin=1e-9)
        vis = ts >= tmax
        vis_all[ys, xs] &= vis | (cos <= 0)
        contrib = alb / np.pi * E * np.maximum(cos, 0)[:, None] * vis[:, None]
        L[ys, xs] += contrib
    return L, vis_all


def check_direct(c: Checker, scene, img: np.ndarray, cast: dict, a: dict):
    if any(l["type"] == "area" for l in scene.lights):
        return
    Lref, vis = direct_f64(scene, cast)
    s64 = cast["s64"]
    # Compare away from silhouettes and shadow edges: pixels whose 3x3 neighbourhood has one
    # shape and one visibility, and where Mitsuba's shape agrees.
    h, w = s64.shape
    pad_s = np.pad(s64, 1, mode="edge")
    pad_v = np.pad(vis, 1, mode="edge")
    uniform = np.ones((h, w), bool)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            uniform &= (pad_s[dy:dy + h, dx:dx + w] == s64) & (pad_v[dy:dy + h, dx:dx + w] == vis)
    sel = uniform & (a["shape"].astype(int) == s64)
    # Tolerance: 1e-4 relative, plus what float32 rounding of the shading point P does to
    # cos/r^2 (dominant far from the origin: |dP| ~ eps32 |P|): 2|dP|/r + |dP|/(r cos).
    o, D, t64 = cast["o"], cast["D"], cast["t64"]
    P = o + np.where(np.isfinite(t64), t64, 0)[..., None] * D
    dP = 2 * EPS32 * math.sqrt(3) * (1 + np.max(np.abs(P), axis=-1))
    rel_tol = np.full((h, w), 1e-4)
    for l in scene.lights:
        if l["type"] == "point":
            r = np.linalg.norm(np.asarray(l["position"]) - P, axis=-1)
            rel_tol += 3 * dP / r + dP / (0.05 * r)
    diff = np.abs(img - Lref)
    tol = rel_tol[..., None] * np.abs(Lref) + 1e-6
    good = np.all(diff <= tol, axis=-1)
    frac = np.count_nonzero(good & sel) / max(1, np.count_nonzero(sel))
    relerr = (np.max(diff / (np.abs(Lref) + 1e-6), axis=-1))[sel]
    c.check(frac >= 0.999, "direct: == float64 albedo/pi * I cos / r^2 with shadows",
            f"{frac * 100:.2f}% of {np.count_nonzero(sel)} interior pixels within tolerance "
            f"(median {np.median(rel_tol[sel]):.0e} relative); median rel err "
            f"{np.median(relerr):.1e}, p99 {np.quantile(relerr, 0.99):.1e}")
    c.check(bool(np.all(np.isfinite(img)) and np.all(img >= 0)), "direct: finite, >= 0")

    if scene.name == "sphere_plane_point":
        # The hand computation, spelled out for one pixel on the plane and one on the sphere.
        light = scene.lights[0]
        for want in (1, 0):
            ys, xs = np.nonzero(sel & vis & (s64 == want))
            k = len(ys) // 2
            y, x = ys[k], xs[k]
            P = o + t64[y, x] * D[y, x]
            n = rc.normal_at(scene, want, 0, P)
            to_l = np.asarray(light["position"]) - P
            r2 = float(to_l @ to_l)
            cos = float(n @ to_l) / math.sqrt(r2)
            albedo = np.asarray(scene.materials[scene.shapes[want]["material"]]["albedo"])
            hand = albedo / math.pi * np.asarray(light["intensity"]) * cos / r2
            rel = np.max(np.abs(img[y, x] - hand) / hand)
            c.check(rel < 1e-4, f"direct: pixel ({x}, {y}) on shape {want}: albedo/pi*I*cos/r^2 "
                    f"= {hand[0]:.6f} (cos {cos:.4f}, r^2 {r2:.4f}) vs Mitsuba {img[y, x, 0]:.6f}",
                    f"rel {rel:.1e}")


# ---------------------------------------------------------------------------------------------
# Tier 3
# ---------------------------------------------------------------------------------------------


def check_path(c: Checker, scene, out: Path, meta: dict, quick: bool, a: dict):
    mean = np.stack([read_exr(out / "mitsuba_path.exr")[k] for k in "RGB"], -1).astype(float)
    var = np.stack([read_exr(out / "mitsuba_path_var.exr")[k] for k in "RGB"], -1).astype(float)
    svar = np.stack([read_exr(out / "mitsuba_path_sample_var.exr")[k] for k in "RGB"], -1)
    info = meta["renders"]["path"]
    spp = info["spp"]
    c.check(bool(np.all(np.isfinite(mean)) and np.all(mean >= 0) and np.all(var >= 0)),
            "path: mean and variance finite, >= 0")
    c.check(bool(np.allclose(var * spp, svar, rtol=1e-6, atol=0)),
            "path: sample_var == var * spp")
    rse = np.sqrt(var) / np.maximum(mean, 1e-8)
    lit = np.mean(mean, -1) > 0.01 * np.mean(mean)
    c.check(bool(np.median(rse[lit]) < 0.03), "path: median relative standard error < 3%",
            f"{np.median(rse[lit]) * 100:.2f}% at {spp} spp")

    # Directly visible emitter: pixels fully inside an area light's shape see at least its
    # radiance (plus what the lamp's own diffuse BSDF reflects).
    for l in scene.lights:
        if l["type"] != "area":
            continue
        s = a["shape"].astype(int)
        h, w = s.shape
        pad = np.pad(s, 1, mode="edge")
        full = np.ones((h, w), bool)
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                full &= pad[dy:dy + h, dx:dx + w] == l["shape"]
        if full.any():
            Le = np.asarray(l["radiance"])
            ok = np.all(mean[full] >= Le * (1 - 1e-5), axis=-1)
            c.check(bool(ok.all()), f"path: pixels inside lamp shape {l['shape']} >= radiance "
                    f"{Le.tolist()}", f"{np.count_nonzero(full)} pixels")

    if quick:
        return
    # Validate the variance image: a fresh, independent render (other seeds) passes the
    # per-pixel Z-test against the reference, Sidak-corrected at alpha = 0.01 with Mitsuba's
    # test_renders.py acceptance (>= 99.75% of pixel channels). The test render's own variance
    # (from its batches) enters the denominator (Welch form): the glass and mirror caustics
    # are heavy-tailed, so a variance estimated from the reference alone is too small exactly
    # where the reference happened to miss the rare bright paths.
    import generate as g
    import mitsuba as mi
    import tempfile

    import to_mitsuba as tm

    test_spp, test_batches = 1024, 16
    with tempfile.TemporaryDirectory() as tmp:
        plain, _ = tm.build(scene, Path(tmp))
        d = dict(plain)
        d["sensor"] = tm.sensor_dict(scene.camera, {"type": "independent",
                                                     "sample_count": test_spp // test_batches})
        d["integrator"] = info["integrator"]
        msc = g.load(d)
        runs = np.stack([np.array(mi.render(msc, spp=test_spp // test_batches,
                                            seed=50_000_000 + 16 * k), dtype=np.float64)[..., :3]
                         for k in range(test_batches)])
    x = runs.mean(0)
    var_x = runs.var(0, ddof=1) / test_batches
    alpha = 1 - (1 - 0.01) ** (1 / (x.shape[0] * x.shape[1]))
    z = np.abs(x - mean) / np.sqrt(np.maximum(var_x + var, 1e-12))
    p = np.vectorize(lambda v: math.erfc(v / math.sqrt(2)))(z)
    passrate = np.count_nonzero(p > alpha) / p.size
    # For information: the same test with the reference's variance only (sigma^2/n + var).
    z_ref = np.abs(x - mean) / np.sqrt(np.maximum(svar / test_spp + var, 1e-12))
    c.check(passrate >= 0.9975, f"path: fresh {test_spp}-spp render passes the Z-test against "
            "the reference and its variance", f"pass rate {passrate * 100:.2f}% (alpha "
            f"{alpha:.1e}), mean z^2 {np.mean(z ** 2):.2f}, |z|>3: {np.mean(z > 3) * 100:.2f}%; "
            f"with the reference's variance alone: |z|>3: {np.mean(z_ref > 3) * 100:.2f}%")


# ---------------------------------------------------------------------------------------------
# Camera JSON and meta
# ---------------------------------------------------------------------------------------------


def check_camera(c: Checker, path: Path):
    print(f"camera: {path}")
    if not path.exists():
        c.check(False, "camera: mitsuba_rays.json exists")
        return
    doc = json.loads(path.read_text())
    setups = doc["setups"]
    c.check(len(setups) >= 3, "camera: 3 or more set-ups", f"{len(setups)}")
    worst_d, worst_o, worst_len = 0.0, 0.0, 0.0
    for s in setups:
        cam = s["camera"]
        o, D = rc.camera_rays(cam)
        for r in s["rays"]:
            x, y = r["pixel"]
            d = np.asarray(r["direction"])
            worst_len = max(worst_len, abs(np.linalg.norm(d) - 1))
            worst_d = max(worst_d, float(np.linalg.norm(d - D[y, x])))
            ro = np.asarray(r["origin"]) + r["near_t"] * d
            worst_o = max(worst_o, float(np.linalg.norm(ro - np.asarray(r["mitsuba_ray_origin"]))
                                         / (1 + np.max(np.abs(ro)))))
    c.check(worst_len < 1e-6, "camera: unit directions", f"max ||d|-1| {worst_len:.1e}")
    c.check(worst_o < 1e-6, "camera: origin + near_t * d == Mitsuba's ray origin",
            f"max rel {worst_o:.1e}")
    c.check(worst_d < 2e-6, "camera: Mitsuba's directions == our float64 pinhole",
            f"max |d - d64| {worst_d:.1e}")


def check_meta(c: Checker, meta: dict):
    need = ["versions", "variant", "date", "renders", "mitsuba_dict", "camera"]
    c.check(all(k in meta for k in need), "meta: required keys")
    for k in ("mitsuba", "drjit", "embreex", "numpy", "python"):
        c.check(k in meta["versions"], f"meta: version of {k}")
    for name, r in meta["renders"].items():
        c.check("wall_time_s" in r, f"meta: wall time of {name}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scene", nargs="+", action="extend", metavar="NAME")
    ap.add_argument("--out", type=Path, default=HERE / "images")
    ap.add_argument("--scenes-dir", type=Path, default=HERE / "scenes")
    ap.add_argument("--camera-json", type=Path, default=HERE / "camera" / "mitsuba_rays.json")
    ap.add_argument("--quick", action="store_true", help="skip the Z-test renders")
    args = ap.parse_args(argv)

    c = Checker()
    files = sorted(args.scenes_dir.glob("*.toml"))
    if args.scene:
        files = [f for f in files if f.stem in set(args.scene)]
    for f in files:
        scene = load_scene(f)
        out = args.out / scene.name
        print(f"{scene.name}:")
        if not (out / "meta.json").exists():
            c.check(False, f"{out}/meta.json exists")
            continue
        meta = json.loads((out / "meta.json").read_text())
        check_meta(c, meta)
        a = read_exr(out / "mitsuba_aov.exr")
        cast = check_aov(c, scene, a)
        if (out / "embree.exr").exists():
            check_embree(c, scene, read_exr(out / "embree.exr"), a)
        if (out / "mitsuba_direct.exr").exists():
            di = read_exr(out / "mitsuba_direct.exr")
            check_direct(c, scene, np.stack([di[k] for k in "RGB"], -1).astype(float), cast, a)
        if (out / "mitsuba_path.exr").exists():
            check_path(c, scene, out, meta, args.quick, a)
    if not args.scene:
        check_camera(c, args.camera_json)

    print(f"\n{c.count - len(c.failures)} passed, {len(c.failures)} failed")
    for f in c.failures:
        print(f"  FAILED: {f}")
    return 1 if c.failures else 0


if __name__ == "__main__":
    sys.exit(main())
