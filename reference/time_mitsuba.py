"""Time Mitsuba 3 (scalar_rgb) rendering one of our scenes, for raycheck-vs-Mitsuba timings.

    reference/.venv/bin/python reference/time_mitsuba.py SCENE.toml --integrator path --spp 64

Builds the same Mitsuba dict as generate.py (same camera, materials, shapes, max_depth; an
`independent` sampler and a box filter for path/direct with spp > 1, exact pixel centres for
spp = 1), renders once to warm up the scene (excluded), then times `mi.render` and prints one
line: `mitsuba <integrator> <spp> spp: <seconds> s (<threads> threads)`.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import mitsuba as mi  # noqa: E402

mi.set_variant("scalar_rgb")

import generate as gen  # noqa: E402
import to_mitsuba as tm  # noqa: E402
from scenefmt import load_scene  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", type=Path)
    ap.add_argument("--integrator", choices=["path", "direct", "aov"], default="path")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--threads", type=int, default=0, help="0 = Mitsuba's default (all cores)")
    args = ap.parse_args()
    if args.threads:
        import drjit as dr
        dr.set_thread_count(args.threads)
    scene = load_scene(args.scene)
    with tempfile.TemporaryDirectory() as ply:
        plain, _info = tm.build(scene, Path(ply))
        d = dict(plain)
        sampler = gen.pixel_stratified() if args.spp == 1 else {"type": "independent", "sample_count": args.spp}
        d["sensor"] = tm.sensor_dict(scene.camera, sampler)
        if args.integrator == "path":
            d["integrator"] = {"type": "path", "max_depth": scene.render.get("max_depth", gen.DEFAULT_MAX_DEPTH),
                               "rr_depth": gen.RR_DEPTH, "hide_emitters": False}
        elif args.integrator == "direct":
            d["integrator"] = {"type": "direct"}
        else:
            d["integrator"] = {"type": "aov", "aovs": "dd:depth,nn:geo_normal"}
        msc = gen.load(d)
        mi.render(msc, spp=1, seed=0)  # warm-up (scene set-up, kernel caches)
        t0 = time.perf_counter()
        mi.render(msc, spp=args.spp, seed=1)
        wall = time.perf_counter() - t0
    import drjit as dr
    print(f"mitsuba {args.integrator} {args.spp} spp: {wall:.3f} s ({dr.thread_count()} threads)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
