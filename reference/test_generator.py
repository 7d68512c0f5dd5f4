#!/usr/bin/env python3
"""Unit tests of the scene reader and the Mitsuba mapping (stdlib unittest; no rendering).

    reference/.venv/bin/python reference/test_generator.py
"""

import sys
import tempfile
import textwrap
import unittest
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import to_mitsuba as tm  # noqa: E402
from scenefmt import SceneError, load_scene  # noqa: E402

BASE = """
[camera]
origin = [0.0, 1.0, 5.0]
target = [0.0, 0.5, 0.0]
up     = [0.0, 1.0, 0.0]
fov    = 40
width  = 8
height = 6

[materials.white]
type   = "diffuse"
albedo = [0.8, 0.8, 0.8]
"""


def scene_from(text: str):
    d = tempfile.mkdtemp()
    p = Path(d) / "t.toml"
    p.write_text(textwrap.dedent(BASE) + textwrap.dedent(text))
    return load_scene(p)


class ReaderTests(unittest.TestCase):
    def test_every_reference_scene_parses(self):
        files = sorted((HERE / "scenes").glob("*.toml"))
        self.assertGreaterEqual(len(files), 8)
        for f in files:
            load_scene(f)

    def test_unknown_field_is_an_error(self):
        with self.assertRaisesRegex(SceneError, "unknown field.*colour"):
            scene_from('[[shapes]]\ntype = "sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n'
                       'material = "white"\ncolour = [1.0, 0.0, 0.0]\n')

    def test_missing_field_is_an_error(self):
        with self.assertRaisesRegex(SceneError, "missing required field `radius`"):
            scene_from('[[shapes]]\ntype = "sphere"\ncenter = [0.0, 0.0, 0.0]\nmaterial = "white"\n')

    def test_unknown_top_level_key(self):
        with self.assertRaisesRegex(SceneError, "unknown top-level"):
            scene_from("[sky]\ncolor = [1.0, 1.0, 1.0]\n")

    def test_area_light_shape_index_checked(self):
        with self.assertRaisesRegex(SceneError, "not a shape index"):
            scene_from('[[lights]]\ntype = "area"\nshape = 3\nradiance = [1.0, 1.0, 1.0]\n')

    def test_phong_is_refused_by_the_mapping(self):
        s = scene_from('[materials.shiny]\ntype = "phong"\nalbedo = [0.5, 0.5, 0.5]\n'
                       'specular = [0.5, 0.5, 0.5]\nexponent = 20\n')
        with self.assertRaisesRegex(SceneError, "phong.*no Mitsuba counterpart"):
            tm.build(s, Path(tempfile.mkdtemp()))


class QuadricTests(unittest.TestCase):
    B = {"min": [-5.0, -5.0, -5.0], "max": [5.0, 5.0, 5.0]}

    def test_cylinder_along_y(self):
        q = tm.classify_quadric([1, 0, 1, 0, 0, 0, 0.5, 0, 2.5, 1.484375],
                                {"min": [-0.75, 0.0, -1.75], "max": [0.25, 1.25, -0.75]}, "t")
        self.assertEqual(q["kind"], "cylinder")
        self.assertEqual(q["p0"], [-0.25, 0.0, -1.25])
        self.assertEqual(q["p1"], [-0.25, 1.25, -1.25])
        self.assertAlmostEqual(q["radius"], 0.375, places=15)
        self.assertFalse(q["flip"])

    def test_negated_cylinder_flips_normals(self):
        q = tm.classify_quadric([-1, 0, -1, 0, 0, 0, 0, 0, 0, 1], self.B, "t")
        self.assertTrue(q["flip"])
        self.assertAlmostEqual(q["radius"], 1.0)

    def test_sphere(self):
        q = tm.classify_quadric([2, 2, 2, 0, 0, 0, -4, 0, 0, 0], self.B, "t")
        self.assertEqual(q["kind"], "sphere")
        self.assertEqual(q["center"], [1.0, 0.0, 0.0])
        self.assertAlmostEqual(q["radius"], 1.0)

    def test_refusals(self):
        with self.assertRaisesRegex(SceneError, "cross terms"):
            tm.classify_quadric([1, 0, 1, 1, 0, 0, 0, 0, 0, -1], self.B, "t")
        with self.assertRaisesRegex(SceneError, "no exact Mitsuba counterpart"):
            tm.classify_quadric([1, -1, 1, 0, 0, 0, 0, 0, 0, -1], self.B, "t")  # hyperboloid
        with self.assertRaisesRegex(SceneError, "bounds cut the cylinder"):
            tm.classify_quadric([1, 0, 1, 0, 0, 0, 0, 0, 0, -1],
                                {"min": [0.0, 0.0, -2.0], "max": [2.0, 1.0, 2.0]}, "t")
        with self.assertRaisesRegex(SceneError, "clipped sphere"):
            tm.classify_quadric([1, 1, 1, 0, 0, 0, 0, 0, 0, -1],
                                {"min": [-2.0, 0.0, -2.0], "max": [2.0, 2.0, 2.0]}, "t")


class GeometryTests(unittest.TestCase):
    def test_frames_are_right_handed_and_exact_on_axes(self):
        for n in ([0, 1, 0], [0, -1, 0], [0, 0, 1], [1, 0, 0], [0.1, 1, 0.3], [-1, 2, -3]):
            s, t, nn = tm.frame(n)
            np.testing.assert_allclose(np.cross(s, t), nn, atol=1e-15)
            self.assertAlmostEqual(float(s @ nn), 0.0, places=15)
        s, t, n = tm.frame([0, 1, 0])
        self.assertTrue(set(np.concatenate([s, t, n]).tolist()) <= {0.0, 1.0, -1.0})

    def test_box_triangles_face_outwards(self):
        v, f = tm.box_triangles([0, 0, 0], [1, 2, 3])
        v = np.asarray(v, float)
        c = v.mean(axis=0)
        for tri in f:
            a, b, d = v[tri]
            n = np.cross(b - a, d - a)
            self.assertGreater(float(n @ ((a + b + d) / 3 - c)), 0)


if __name__ == "__main__":
    unittest.main(verbosity=1)
