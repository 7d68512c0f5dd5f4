#!/usr/bin/env python3
"""Embree alone, the same rays on different CPUs (measurement tool, not used by the generator).

    same_rays.py dump RAYS.npz [SCENE]      the scene's triangles and Mitsuba's camera rays
                                            (needs Mitsuba: run natively)
    same_rays.py cast RAYS.npz OUT.npz      embreex ray casts only (no Mitsuba, no drjit: runs
                                            where drjit cannot, e.g. `qemu-x86_64 -cpu Nehalem`)
    same_rays.py compare A.npz B.npz ...    t of B, C, ... against A in f32 ulps

Isolates Embree's kernels from Mitsuba's camera: e.g. on this machine
    qemu-x86_64 -cpu Nehalem reference/.venv/bin/python reference/isa/same_rays.py cast ...
runs embreex's SSE4.2 kernels on an emulated CPU.
"""

import sys
from pathlib import Path

import numpy as np

REF = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REF))


def dump(rays: str, scene_name: str = "mesh") -> None:
    import tempfile

    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    import generate as g
    import to_mitsuba as tm
    from scenefmt import load_scene

    s = load_scene(REF / "scenes" / f"{scene_name}.toml")
    if not tm.all_triangles(s):
        raise SystemExit(f"{scene_name}: not an all-triangle scene")
    with tempfile.TemporaryDirectory() as tmp:
        plain, info = tm.build(s, Path(tmp))
        d = dict(plain)
        d["sensor"] = tm.sensor_dict(s.camera, g.pixel_stratified())
        msc = g.load(d)
        o_cam, _, dirs, _ = g.camera_rays(msc.sensors()[0], s.camera["width"], s.camera["height"])
    arrs = {"o": o_cam.astype(np.float32), "d": dirs.reshape(-1, 3).astype(np.float32)}
    for k, si in enumerate(info["shapes"]):
        arrs[f"v{k}"], arrs[f"f{k}"] = si["vertices"], si["faces"]
    np.savez(rays, n=len(info["shapes"]), **arrs)


def cast(rays: str, out: str) -> None:
    # The generator's Embree step (generate.render_embree) without Mitsuba.
    import embreex.mesh_construction as emc
    import embreex.rtcore_scene as ers

    z = np.load(rays)
    es = ers.EmbreeScene()
    for k in range(int(z["n"])):
        emc.TriangleMesh(es, np.ascontiguousarray(z[f"v{k}"], np.float32),
                         np.ascontiguousarray(z[f"f{k}"], np.int32))
    d = np.ascontiguousarray(z["d"])
    o = np.ascontiguousarray(np.repeat(z["o"][None], len(d), 0))
    r = es.run(o, d, output=1)
    np.savez(out, t=r["tfar"], prim=r["primID"], geom=r["geomID"])


def compare(base: str, others: list) -> None:
    from compare_exr import ulp_distance

    a = np.load(base)
    for o in others:
        b = np.load(o)
        u = ulp_distance(a["t"], b["t"])
        ids = int(np.count_nonzero((a["prim"] != b["prim"]) | (a["geom"] != b["geom"])))
        print(f"{o} vs {base}: t differs at {int(np.count_nonzero(u))} of {u.size} rays, "
              f"max {int(u.max())} f32 ulps; ids differ at {ids}")


if __name__ == "__main__":
    cmd, args = (sys.argv[1], sys.argv[2:]) if len(sys.argv) > 2 else (None, [])
    if cmd == "dump":
        dump(*args)
    elif cmd == "cast" and len(args) == 2:
        cast(*args)
    elif cmd == "compare" and len(args) >= 2:
        compare(args[0], args[1:])
    else:
        raise SystemExit(__doc__)
