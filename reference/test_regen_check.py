#!/usr/bin/env python3
"""The regeneration check must still catch real changes of a scene (or of the generator).

    reference/.venv/bin/python reference/test_regen_check.py [SCENE]     (default: mesh)

Copies reference/scenes to a temporary folder, makes perturbed copies of SCENE and runs
check_regen.sh on each (REGEN_SCENES_DIR points it at the copy):
  unchanged                       must pass (the cross-CPU tolerance admits this machine)
  camera fov + 1e-4 degrees       must fail
  one mesh vertex moved by 1e-5   must fail (the first vertex of the triangle seen at the
                                  image centre, moved along that triangle's normal)
  the point light moved by 1e-4   must fail (along x)
  two triangles swapped in the OBJ  must fail (same geometry, other primitive ids)
SCENE must be an ISA-dependent scene (a mesh, so the tolerant comparison is the one tested)
with a point light. Exit 1 if any case goes the wrong way.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from exrio import read_exr  # noqa: E402
from scenefmt import load_scene  # noqa: E402


def replace_once(text: str, pattern: str, repl, what: str) -> str:
    new, n = re.subn(pattern, repl, text, count=1, flags=re.M)
    if n != 1:
        raise SystemExit(f"test_regen_check: cannot find {what} (pattern {pattern!r})")
    return new


def perturb_fov(scenes: Path, name: str) -> str:
    p = scenes / f"{name}.toml"
    fov = load_scene(p).camera["fov"]
    p.write_text(replace_once(p.read_text(), r"^(fov\s*=\s*)\S+", rf"\g<1>{fov + 1e-4!r}",
                              "the camera's fov"))
    return f"fov {fov} -> {fov + 1e-4!r}"


def perturb_light(scenes: Path, name: str) -> str:
    p = scenes / f"{name}.toml"
    scene = load_scene(p)
    pos = next(l["position"] for l in scene.lights if l["type"] == "point")
    new = [pos[0] + 1e-4, pos[1], pos[2]]
    text = p.read_text()
    # The `position` line of the first point light (the first `position =` after its type).
    i = text.index('type      = "point"') if 'type      = "point"' in text else text.index('"point"')
    head, tail = text[:i], text[i:]
    tail = replace_once(tail, r"^(position\s*=\s*)\[[^\]]*\]",
                        r"\g<1>[" + ", ".join(repr(float(v)) for v in new) + "]",
                        "the point light's position")
    p.write_text(head + tail)
    return f"light {pos} -> {new}"


def perturb_vertex(scenes: Path, name: str) -> str:
    """Move the first vertex of the mesh triangle seen at the image centre by 1e-5 along that
    triangle's normal (off the surface: a move within the triangle's plane leaves the triangle's
    normal and the depths of the pixels inside it unchanged, so only pixels within 1e-5 of an
    edge could see it, and there are none at this resolution)."""
    scene = load_scene(scenes / f"{name}.toml")
    aov = read_exr(HERE / "images" / name / "mitsuba_aov.exr")
    h, w = aov["t"].shape
    y, x = h // 2, w // 2
    shape, prim = int(aov["shape"][y, x]), int(aov["prim"][y, x])
    s = scene.shapes[shape] if shape >= 0 else None
    if s is None or s["type"] != "mesh":
        raise SystemExit(f"test_regen_check: the centre pixel of {name} does not see a mesh")
    obj = scenes / s["file"]
    lines = obj.read_text().splitlines(keepends=True)
    faces = [ln for ln in lines if ln.startswith("f ")]
    vidx = int(faces[prim].split()[1].split("/")[0]) - 1  # OBJ indices start at 1
    vlines = [k for k, ln in enumerate(lines) if ln.startswith("v ")]
    k = vlines[vidx]
    xyz = [float(v) for v in lines[k].split()[1:4]]
    tri = [[float(v) for v in lines[vlines[int(f.split("/")[0]) - 1]].split()[1:4]]
           for f in faces[prim].split()[1:4]]
    n = np.cross(np.subtract(tri[1], tri[0]), np.subtract(tri[2], tri[0]))
    moved = (np.asarray(xyz) + 1e-5 * n / np.linalg.norm(n)).tolist()
    lines[k] = "v " + " ".join(repr(v) for v in moved) + "\n"
    obj.write_text("".join(lines))
    return f"{s['file']} vertex {vidx + 1} (of triangle {prim} at pixel {x},{y}) {xyz} -> {moved}"


def perturb_face_order(scenes: Path, name: str) -> str:
    """Swap the triangle seen at the image centre with the mesh's last triangle: the geometry is
    unchanged, only primitive ids move (t, P, N identical), so only the id rule (ties must lie
    on both triangles) can catch it."""
    scene = load_scene(scenes / f"{name}.toml")
    aov = read_exr(HERE / "images" / name / "mitsuba_aov.exr")
    h, w = aov["t"].shape
    shape, prim = int(aov["shape"][h // 2, w // 2]), int(aov["prim"][h // 2, w // 2])
    obj = scenes / scene.shapes[shape]["file"]
    lines = obj.read_text().splitlines(keepends=True)
    fl = [k for k, ln in enumerate(lines) if ln.startswith("f ")]
    a, b = fl[prim], fl[-1]
    lines[a], lines[b] = lines[b], lines[a]
    obj.write_text("".join(lines))
    return f"{obj.name} triangles {prim} and {len(fl) - 1} swapped"


CASES = [("unchanged", None, 0), ("fov + 1e-4 deg", perturb_fov, 1),
         ("vertex + 1e-5", perturb_vertex, 1), ("light + 1e-4", perturb_light, 1),
         ("2 faces swapped", perturb_face_order, 1)]


def main() -> int:
    name = sys.argv[1] if len(sys.argv) > 1 else "mesh"
    failures = 0
    for label, perturb, want in CASES:
        with tempfile.TemporaryDirectory(prefix="raycheck_perturb_") as tmp:
            scenes = Path(tmp) / "scenes"
            shutil.copytree(HERE / "scenes", scenes)
            what = perturb(scenes, name) if perturb else "no change"
            env = dict(os.environ, REGEN_SCENES_DIR=str(scenes))
            r = subprocess.run([str(HERE / "check_regen.sh"), name], env=env,
                               capture_output=True, text=True)
            caught = [ln.strip() for ln in r.stdout.splitlines() if ln.startswith("MISMATCH")]
            verdict = "caught" if r.returncode == 1 else ("passes" if r.returncode == 0
                                                          else f"error {r.returncode}")
            good = r.returncode == want
            failures += not good
            print(f"{'ok  ' if good else 'FAIL'} {label:16s} {verdict:7s} ({what})")
            for ln in caught:
                print(f"       {ln}")
            if r.returncode not in (0, 1):
                print(r.stdout + r.stderr)
    print("test_regen_check: " + ("all cases as expected" if not failures
                                  else f"{failures} case(s) NOT as expected"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
