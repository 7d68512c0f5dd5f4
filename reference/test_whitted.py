#!/usr/bin/env python3
"""Checks of the generator's Whitted integrator (generate.py, MitsubaWhitted) against Mitsuba's
own `direct` integrator, where both must agree: on scenes with diffuse surfaces and delta lights
only, Whitted shading is exactly direct lighting.

    reference/.venv/bin/python reference/test_whitted.py     # ~5 s
"""

import sys
import unittest
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import generate as g  # noqa: E402
import to_mitsuba as tm  # noqa: E402
from exrio import read_exr  # noqa: E402
from scenefmt import load_scene  # noqa: E402

# Mitsuba's `direct` and the Whitted step evaluate the same float32 BSDF and emitter calls; the
# sums differ only in order and in float64 accumulation (measured max 1.5e-8 sphere_plane_point,
# 2.8e-7 quadric).
TOLERANCE = 1e-6


def whitted_image(scene, drop_light=None):
    """The Whitted step's radiance for every pixel (without writing files)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        plain, _ = tm.build(scene, Path(tmp))
        if drop_light is not None:
            plain = {k: v for k, v in plain.items() if k != f"light_{drop_light:03d}"}
        d = dict(plain)
        d["sensor"] = tm.sensor_dict(scene.camera, g.pixel_stratified())
        msc = g.load(d)
        wh = g.MitsubaWhitted(scene, msc, 8)
        w, h = scene.camera["width"], scene.camera["height"]
        _, o, dirs, _ = g.camera_rays(msc.sensors()[0], w, h)
        img = np.zeros((h, w, 3))
        for y in range(h):
            for x in range(w):
                ray = g.mi.Ray3f(g.mi.ScalarPoint3f(*o[y, x]), g.mi.ScalarVector3f(*dirs[y, x]))
                ray.maxt = tm.FAR_CLIP
                img[y, x] = wh.trace(ray, 0, [])
        return img


class WhittedEqualsDirect(unittest.TestCase):
    def compare(self, name, drop_light=None):
        scene = load_scene(HERE / "scenes" / f"{name}.toml")
        ref = read_exr(HERE / "images" / name / "mitsuba_direct.exr")
        ref = np.stack([ref[c] for c in "RGB"], -1).astype(np.float64)
        return float(np.max(np.abs(whitted_image(scene, drop_light) - ref)))

    def test_diffuse_scenes_with_delta_lights(self):
        # sphere_plane_point: one point light; quadric: a point and a directional light.
        for name in ("sphere_plane_point", "quadric"):
            err = self.compare(name)
            print(f"{name}: max |whitted - mitsuba direct| = {err:.2e}")
            self.assertLess(err, TOLERANCE, name)

    def test_the_comparison_can_fail(self):
        # Without its directional light the Whitted render no longer matches `direct`.
        err = self.compare("quadric", drop_light=1)
        print(f"quadric without light 1: max |Δ| = {err:.2e}")
        self.assertGreater(err, 1e3 * TOLERANCE)


if __name__ == "__main__":
    unittest.main()
