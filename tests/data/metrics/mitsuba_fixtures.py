#!/usr/bin/env python3
"""Writes tiny EXR fixtures with Mitsuba 3's own writer (`mi.Bitmap.write`) for tests/image_io.rs.

Run with the reference generator's pinned venv (reference/requirements.txt, Mitsuba 3.9.1):
    reference/setup_venv.sh && reference/.venv/bin/python tests/data/metrics/mitsuba_fixtures.py

- mitsuba_rgba_f32.exr / mitsuba_rgba_f16.exr: 4×3 RGBA, R = x + 10·y, G = x/2, B = y/4, A = 1
  (float32 and half components).
- mitsuba_aov.exr: a 6×4 render of the `aov` integrator (depth, geometric normal, shape and
  primitive index) of a unit sphere seen from z = 5, stratified sampler, 1 spp, no jitter.
"""

from pathlib import Path

import mitsuba as mi
import numpy as np

HERE = Path(__file__).resolve().parent


def main() -> None:
    mi.set_variant("scalar_rgb")
    h, w = 3, 4
    rgba = np.zeros((h, w, 4), np.float32)
    for y in range(h):
        for x in range(w):
            rgba[y, x] = [x + 10 * y, 0.5 * x, 0.25 * y, 1.0]
    bmp = mi.Bitmap(rgba, mi.Bitmap.PixelFormat.RGBA)
    bmp.write(str(HERE / "mitsuba_rgba_f32.exr"))
    bmp.convert(component_format=mi.Struct.Type.Float16).write(str(HERE / "mitsuba_rgba_f16.exr"))

    scene = mi.load_dict({
        "type": "scene",
        "integrator": {
            "type": "aov",
            "aovs": "dd.y:depth,nn:geo_normal,si:shape_index,pi:prim_index",
        },
        "sensor": {
            "type": "perspective",
            "fov": 40,
            "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": 6, "height": 4, "rfilter": {"type": "box"}},
            "sampler": {"type": "stratified", "sample_count": 1, "jitter": False},
        },
        "sphere": {"type": "sphere", "radius": 1.0},
    })
    mi.render(scene)
    scene.sensors()[0].film().bitmap().write(str(HERE / "mitsuba_aov.exr"))


if __name__ == "__main__":
    main()
