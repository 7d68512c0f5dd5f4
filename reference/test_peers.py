"""Tests of reference/peers.py: the JSON schema of a --quick run (and that the schema check rejects
altered documents), that --memory-meshes makes one row per mesh with its copies, that the leak
count catches a broken watertight export (a mesh with a hole where the ray leaves) in every mode,
and that an llvm_ad_rgb that cannot run is recorded as null with the reason.

    reference/.venv/bin/python reference/test_peers.py        # ~15-40 s (runs peers.py three times)

Needs the release build of raycheck and its examples (scripts/peers.sh does the set-up).
"""
from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

PACKAGES = {"mitsuba", "drjit", "embreex", "numpy", "python"}
RAY_KEYS = {"mesh": str, "triangles": int, "rays": int, "threads": int,
            "embree_default_mrays": float, "embree_robust_mrays": float, "raycheck_f32_mrays": float}
LEAK_KEYS = {"mode": str, "rays": int, "misses": int}
MITSUBA_KEYS = {"scene": str, "integrator": str, "spp": int, "threads": int,
                "scalar_rgb_s": float, "llvm_ad_rgb_s": (float, type(None)), "raycheck_s": float}
PRECISION_KEYS = {"scene": str, "integrator": str, "width": int, "height": int, "threads": int,
                  "f64_s": float, "mp53_s": float, "mp256_s": float}
MEMORY_KEYS = {"mesh": str, "triangles": int, "width": int, "height": int, "threads": int,
               "f64_rss_mb": float, "mp256_rss_mb": float, "f64_build_s": float, "mp256_build_s": float}
LEAK_MODES = {"embree-default", "embree-robust", "raycheck-watertight-f32", "raycheck-moller-trumbore-f32"}


def check_schema(doc: dict) -> None:
    """Raises AssertionError unless `doc` has exactly the schema the report reads."""
    assert set(doc) == {"kind", "packages", "commands", "embree_rays", "embree_leaks", "precisions", "memory",
                        "mitsuba"}, sorted(doc)
    assert doc["kind"] == "peers", doc["kind"]
    assert set(doc["packages"]) == PACKAGES, sorted(doc["packages"])
    assert all(isinstance(v, str) and v for v in doc["packages"].values()), doc["packages"]
    assert doc["commands"] and all(isinstance(c, str) and c for c in doc["commands"]), doc["commands"]

    def rows(name: str, keys: dict) -> None:
        assert isinstance(doc[name], list), name
        for row in doc[name]:
            assert set(row) == set(keys), f"{name}: keys {sorted(row)}"
            for k, ty in keys.items():
                v = row[k]
                # JSON numbers: an int is a fine float; a bool is never a number here.
                ok = isinstance(v, ty) or (ty is float and isinstance(v, int)) or \
                    (isinstance(ty, tuple) and float in ty and isinstance(v, int))
                assert ok and not isinstance(v, bool), f"{name}.{k} = {v!r}"
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    assert v >= 0, f"{name}.{k} = {v!r}"

    rows("embree_rays", RAY_KEYS)
    rows("embree_leaks", LEAK_KEYS)
    rows("mitsuba", MITSUBA_KEYS)
    rows("precisions", PRECISION_KEYS)
    rows("memory", MEMORY_KEYS)
    for r in doc["precisions"] + doc["memory"]:
        assert all(v > 0 for k, v in r.items() if k.endswith(("_s", "_mb"))), r
    for r in doc["embree_rays"]:
        assert r["threads"] == 1 and r["rays"] > 0 and r["triangles"] > 0, r
        assert min(r["embree_default_mrays"], r["embree_robust_mrays"], r["raycheck_f32_mrays"]) > 0, r
    if doc["embree_leaks"]:
        assert {r["mode"] for r in doc["embree_leaks"]} == LEAK_MODES, doc["embree_leaks"]
        for r in doc["embree_leaks"]:
            assert r["misses"] <= r["rays"], r


def peers(*args: str, env: dict | None = None) -> tuple[dict, str]:
    """peers.py's JSON document and its stderr."""
    p = subprocess.run([sys.executable, str(HERE / "peers.py"), *args], cwd=ROOT,
                       capture_output=True, text=True, env=None if env is None else dict(os.environ, **env))
    if p.returncode != 0:
        raise RuntimeError(f"peers.py {' '.join(args)} failed:\n{p.stderr[-3000:]}")
    return json.loads(p.stdout), p.stderr


class TestPeers(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.quick, _ = peers("--quick")

    def test_quick_run_has_the_schema(self):
        doc = self.quick
        check_schema(doc)
        self.assertEqual(len(doc["embree_rays"]), 2)
        self.assertEqual({r["scene"] for r in doc["mitsuba"]}, {"cornell_box", "glass", "slide19_path"})
        self.assertEqual(len(doc["precisions"]), 2)
        self.assertEqual(len(doc["memory"]), 1)
        # The same rays: raycheck's and Embree's hit counts are compared by peers.py (stderr);
        # here, that every leak mode saw every exported ray.
        self.assertEqual(len({r["rays"] for r in doc["embree_leaks"]}), 1)

    def test_schema_check_can_fail(self):
        for mutate in (
            lambda d: d.pop("mitsuba"),
            lambda d: d.update(extra=1),
            lambda d: d["packages"].pop("embreex"),
            lambda d: d["embree_rays"][0].update(raycheck_f32_mrays="fast"),
            lambda d: d["embree_rays"][0].pop("threads"),
            lambda d: d["embree_leaks"].pop(),
            lambda d: d["mitsuba"][0].update(llvm_ad_rgb_s="n/a"),
            lambda d: d["mitsuba"][0].update(raycheck_s=True),
            lambda d: d.pop("precisions"),
            lambda d: d["precisions"][0].update(mp256_s="slow"),
            lambda d: d["memory"][0].update(mp256_rss_mb=0.0),
        ):
            bad = copy.deepcopy(self.quick)
            mutate(bad)
            with self.assertRaises(AssertionError):
                check_schema(bad)

    def test_broken_watertight_export_leaks_in_every_mode(self):
        # The broken variant: each mesh loses the triangle its ray leaves through.
        doc, _ = peers("--quick", "--only", "embree_leaks", "--break-watertight")
        check_schema(doc)
        misses = {r["mode"]: r["misses"] for r in doc["embree_leaks"]}
        self.assertEqual(set(misses), LEAK_MODES)
        for mode, n in misses.items():
            self.assertGreater(n, 0, f"{mode} found no leak through the hole: {misses}")
        # The intact meshes: raycheck's watertight f32 and Embree's robust mode leak less than the
        # broken ones, so the counts measure the holes, not noise.
        intact = {r["mode"]: r["misses"] for r in self.quick["embree_leaks"]}
        for mode in ("embree-robust", "raycheck-watertight-f32"):
            self.assertLess(intact[mode], misses[mode], f"{mode}: {intact} vs broken {misses}")

    def test_llvm_variant_that_cannot_run_is_null_with_a_reason(self):
        # An LLVM library drjit cannot load: scalar_rgb and raycheck still time, llvm is null.
        doc, err = peers("--quick", "--only", "mitsuba", "--spp", "2",
                         env={"DRJIT_LIBLLVM_PATH": "/nonexistent/libLLVM.so"})
        check_schema(doc)
        self.assertEqual(len(doc["mitsuba"]), 3)
        for row in doc["mitsuba"]:
            self.assertIsNone(row["llvm_ad_rgb_s"], row)
            self.assertGreater(row["scalar_rgb_s"], 0, row)
        self.assertIn("llvm_ad_rgb on cornell_box: null (ImportError", err)
        self.assertIn("LLVM backend is inactive", err)

    def test_memory_meshes_make_one_row_each_with_their_copies(self):
        # Two copies of the level-3 blob are twice its triangles, in the same schema; a spec
        # that is not LEVELxCOPIES is refused.
        doc, _ = peers("--quick", "--only", "memory", "--memory-meshes", "3x2,3")
        check_schema(doc)
        two, one = doc["memory"]
        self.assertEqual((two["mesh"], one["mesh"]), ("blob level 3 x2", "blob level 3"))
        self.assertEqual(two["triangles"], 2 * one["triangles"])
        self.assertGreater(one["triangles"], 0)
        with self.assertRaises(RuntimeError):
            peers("--quick", "--only", "memory", "--memory-meshes", "3x0")


if __name__ == "__main__":
    unittest.main()
