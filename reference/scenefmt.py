"""Strict reader for raycheck's TOML scene format (design.md §5).

Only the standard library (tomllib) is used, so that the format can be checked without Mitsuba.
Every table is checked against the list of fields it may hold: an unknown field, a missing
required field or a value of the wrong shape is an error that names the file and the field.

The result is plain data (dicts with validated values, floats as Python floats) plus the OBJ
meshes already parsed, so that the Mitsuba converter and the self-check see exactly the same
numbers.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path


class SceneError(ValueError):
    """A scene file that does not follow the format."""


# ---------------------------------------------------------------------------------------------
# Field schemas: name -> (kind, required). Kinds: "vec3", "color", "number", "int", "str",
# "vec3x3" (three points), "bounds" ({min, max}), "coef10".
# ---------------------------------------------------------------------------------------------

CAMERA_FIELDS = {
    "origin": ("vec3", True),
    "target": ("vec3", True),
    "up": ("vec3", True),
    "fov": ("number", True),
    "width": ("int", True),
    "height": ("int", True),
}

MATERIAL_FIELDS = {
    "diffuse": {"type": ("str", True), "albedo": ("color", True)},
    "mirror": {"type": ("str", True), "reflectance": ("color", True)},
    "glass": {"type": ("str", True), "ior": ("number", True)},
    "phong": {
        "type": ("str", True),
        "albedo": ("color", True),
        "specular": ("color", True),
        "exponent": ("number", True),
    },
    "blinn_phong": {
        "type": ("str", True),
        "albedo": ("color", True),
        "specular": ("color", True),
        "exponent": ("number", True),
    },
}

SHAPE_FIELDS = {
    "sphere": {"center": ("vec3", True), "radius": ("number", True)},
    "plane": {"point": ("vec3", True), "normal": ("vec3", True)},
    "disc": {"center": ("vec3", True), "normal": ("vec3", True), "radius": ("number", True)},
    "triangle": {"vertices": ("vec3x3", True)},
    "box": {"min": ("vec3", True), "max": ("vec3", True)},
    "quadric": {"coefficients": ("coef10", True), "bounds": ("bounds", True)},
    "mesh": {"file": ("str", True), "scale": ("number", False), "translate": ("vec3", False)},
}
COMMON_SHAPE_FIELDS = {"type": ("str", True), "material": ("str", True)}

LIGHT_FIELDS = {
    "point": {"type": ("str", True), "position": ("vec3", True), "intensity": ("color", True)},
    "directional": {
        "type": ("str", True),
        "direction": ("vec3", True),
        "irradiance": ("color", True),
    },
    "area": {
        "type": ("str", True),
        "shape": ("int", True),
        "radiance": ("color", True),
        "samples": ("int", False),
    },
}

RENDER_FIELDS = {
    "integrator": ("str", False),
    "precision": ("str", False),
    "spp": ("int", False),
    "max_depth": ("int", False),
    "offset": ("str", False),
}

TOP_LEVEL = {"camera", "materials", "shapes", "lights", "render", "ambient"}


@dataclass
class Mesh:
    """Triangles of an OBJ file after `scale` and `translate` (applied in f64)."""

    vertices: list  # [[x, y, z], ...] float64 values
    faces: list  # [[i, j, k], ...] zero-based, in file order (polygons fanned)
    source: str


@dataclass
class Scene:
    path: Path
    name: str
    camera: dict
    materials: dict
    shapes: list
    lights: list
    render: dict = field(default_factory=dict)
    ambient: list | None = None
    meshes: dict = field(default_factory=dict)  # shape index -> Mesh (for type = "mesh")


# ---------------------------------------------------------------------------------------------
# Value checks
# ---------------------------------------------------------------------------------------------


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_value(where: str, name: str, kind: str, v):
    """Return the value converted to plain floats/ints, or raise SceneError."""

    def fail(what):
        raise SceneError(f"{where}: field `{name}` {what} (got {v!r})")

    if kind == "number":
        if not _is_number(v):
            fail("must be a finite number")
        return float(v)
    if kind == "int":
        if not isinstance(v, int) or isinstance(v, bool):
            fail("must be an integer")
        return v
    if kind == "str":
        if not isinstance(v, str):
            fail("must be a string")
        return v
    if kind in ("vec3", "color"):
        if not (isinstance(v, list) and len(v) == 3 and all(_is_number(x) for x in v)):
            fail("must be an array of 3 finite numbers")
        return [float(x) for x in v]
    if kind == "vec3x3":
        if not (isinstance(v, list) and len(v) == 3):
            fail("must be an array of 3 points")
        return [_check_value(where, f"{name}[{i}]", "vec3", p) for i, p in enumerate(v)]
    if kind == "coef10":
        if not (isinstance(v, list) and len(v) == 10 and all(_is_number(x) for x in v)):
            fail("must be an array of 10 finite numbers [A..J]")
        return [float(x) for x in v]
    if kind == "bounds":
        if not isinstance(v, dict):
            fail("must be a table { min = [..], max = [..] }")
        extra = set(v) - {"min", "max"}
        if extra:
            raise SceneError(f"{where}: unknown field(s) {sorted(extra)} in `{name}`")
        for k in ("min", "max"):
            if k not in v:
                raise SceneError(f"{where}: `{name}` lacks `{k}`")
        b = {k: _check_value(where, f"{name}.{k}", "vec3", v[k]) for k in ("min", "max")}
        if any(lo > hi for lo, hi in zip(b["min"], b["max"])):
            raise SceneError(f"{where}: `{name}.min` must be <= `{name}.max` componentwise")
        return b
    raise AssertionError(kind)


def _check_table(where: str, table, schema: dict) -> dict:
    """Check a table against its schema: no unknown field, every required one present."""
    if not isinstance(table, dict):
        raise SceneError(f"{where}: must be a table")
    unknown = set(table) - set(schema)
    if unknown:
        raise SceneError(f"{where}: unknown field(s) {sorted(unknown)}; allowed: {sorted(schema)}")
    out = {}
    for name, (kind, required) in schema.items():
        if name in table:
            out[name] = _check_value(where, name, kind, table[name])
        elif required:
            raise SceneError(f"{where}: missing required field `{name}`")
    return out


# ---------------------------------------------------------------------------------------------
# OBJ reader (vertices `v` and faces `f`; polygons are fanned (0, i, i+1) in file order)
# ---------------------------------------------------------------------------------------------


def read_obj(path: Path, scale: float = 1.0, translate=(0.0, 0.0, 0.0)) -> Mesh:
    verts, faces = [], []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            parts = line.split("#", 1)[0].split()
            if not parts:
                continue
            if parts[0] == "v":
                if len(parts) not in (4, 5):
                    raise SceneError(f"{path}:{lineno}: `v` needs 3 coordinates")
                x, y, z = (float(c) for c in parts[1:4])
                # scale then translate, in f64 (one rounding to f32 happens later, at the edge)
                verts.append([x * scale + translate[0], y * scale + translate[1],
                              z * scale + translate[2]])
            elif parts[0] == "f":
                idx = []
                for tok in parts[1:]:
                    i = int(tok.split("/")[0])
                    i = i - 1 if i > 0 else len(verts) + i  # OBJ is 1-based; negatives count back
                    if not 0 <= i < len(verts):
                        raise SceneError(f"{path}:{lineno}: vertex index {tok} out of range")
                    idx.append(i)
                if len(idx) < 3:
                    raise SceneError(f"{path}:{lineno}: a face needs 3 or more vertices")
                for k in range(1, len(idx) - 1):
                    faces.append([idx[0], idx[k], idx[k + 1]])
            # vt, vn, o, g, s, usemtl, mtllib: ignored (geometry only)
    if not faces:
        raise SceneError(f"{path}: no faces")
    return Mesh(verts, faces, str(path))


# ---------------------------------------------------------------------------------------------
# Scene
# ---------------------------------------------------------------------------------------------


def load_scene(path) -> Scene:
    """Parse and validate a scene file; raise SceneError naming the file and the field."""
    path = Path(path)
    where0 = str(path)
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{where0}: invalid TOML: {e}") from None

    unknown = set(doc) - TOP_LEVEL
    if unknown:
        raise SceneError(f"{where0}: unknown top-level key(s) {sorted(unknown)}")
    if "camera" not in doc:
        raise SceneError(f"{where0}: missing [camera]")

    # Step 1: camera.
    camera = _check_table(f"{where0} [camera]", doc["camera"], CAMERA_FIELDS)
    if camera["width"] < 1 or camera["height"] < 1:
        raise SceneError(f"{where0} [camera]: width and height must be >= 1")
    if not 0.0 < camera["fov"] < 180.0:
        raise SceneError(f"{where0} [camera]: fov must be in (0, 180) degrees")

    # Step 2: materials (a table of named tables).
    materials = {}
    mats = doc.get("materials", {})
    if not isinstance(mats, dict):
        raise SceneError(f"{where0}: [materials] must be a table of tables")
    for name, m in mats.items():
        where = f"{where0} [materials.{name}]"
        if not isinstance(m, dict) or "type" not in m:
            raise SceneError(f"{where}: needs a `type`")
        if m["type"] not in MATERIAL_FIELDS:
            raise SceneError(f"{where}: unknown material type {m['type']!r}; "
                             f"known: {sorted(MATERIAL_FIELDS)}")
        materials[name] = _check_table(where, m, MATERIAL_FIELDS[m["type"]])

    # Step 3: shapes, in file order (this order is the shape index everywhere).
    shapes, meshes = [], {}
    shape_list = doc.get("shapes", [])
    if not isinstance(shape_list, list):
        raise SceneError(f"{where0}: `shapes` must be an array of tables ([[shapes]])")
    for i, s in enumerate(shape_list):
        where = f"{where0} [[shapes]] #{i}"
        if not isinstance(s, dict) or "type" not in s:
            raise SceneError(f"{where}: needs a `type`")
        if s["type"] not in SHAPE_FIELDS:
            raise SceneError(f"{where}: unknown shape type {s['type']!r}; "
                             f"known: {sorted(SHAPE_FIELDS)}")
        shape = _check_table(where, s, {**COMMON_SHAPE_FIELDS, **SHAPE_FIELDS[s["type"]]})
        if shape["material"] not in materials:
            raise SceneError(f"{where}: material {shape['material']!r} is not defined")
        if shape["type"] in ("sphere", "disc") and shape["radius"] <= 0:
            raise SceneError(f"{where}: radius must be > 0")
        if shape["type"] == "mesh":
            obj = (path.parent / shape["file"]).resolve()
            if not obj.is_file():
                raise SceneError(f"{where}: mesh file {shape['file']!r} not found ({obj})")
            meshes[i] = read_obj(obj, shape.get("scale", 1.0),
                                 shape.get("translate", [0.0, 0.0, 0.0]))
        shapes.append(shape)

    # Step 4: lights.
    lights = []
    light_list = doc.get("lights", [])
    if not isinstance(light_list, list):
        raise SceneError(f"{where0}: `lights` must be an array of tables ([[lights]])")
    for i, l in enumerate(light_list):
        where = f"{where0} [[lights]] #{i}"
        if not isinstance(l, dict) or "type" not in l:
            raise SceneError(f"{where}: needs a `type`")
        if l["type"] not in LIGHT_FIELDS:
            raise SceneError(f"{where}: unknown light type {l['type']!r}; "
                             f"known: {sorted(LIGHT_FIELDS)}")
        light = _check_table(where, l, LIGHT_FIELDS[l["type"]])
        if light["type"] == "area" and not 0 <= light["shape"] < len(shapes):
            raise SceneError(f"{where}: `shape` = {light['shape']} is not a shape index "
                             f"(0..{len(shapes) - 1})")
        lights.append(light)
    area_shapes = [l["shape"] for l in lights if l["type"] == "area"]
    if len(set(area_shapes)) != len(area_shapes):
        raise SceneError(f"{where0}: two area lights on the same shape")

    # Step 5: optional [render] and ambient.
    render = _check_table(f"{where0} [render]", doc.get("render", {}), RENDER_FIELDS)
    ambient = None
    if "ambient" in doc:
        ambient = _check_value(where0, "ambient", "color", doc["ambient"])

    return Scene(path=path, name=path.stem, camera=camera, materials=materials, shapes=shapes,
                 lights=lights, render=render, ambient=ambient, meshes=meshes)
