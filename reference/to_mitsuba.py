"""Convert a parsed raycheck scene (scenefmt.Scene) into a Mitsuba 3 scene dictionary.

The dictionary is built as *plain data* (lists, numbers, strings) so that it can be written
verbatim into meta.json; `instantiate()` turns the `to_world` matrices into Mitsuba transforms
right before `mi.load_dict`.

Mapping (see README.md for the table):
  sphere   -> `sphere` (center, radius)
  triangle -> a one-triangle binary PLY (`ply`, face_normals), vertices as written
  mesh     -> a binary PLY built from our own OBJ parse (so Mitsuba cannot reorder triangles)
  box      -> a 12-triangle PLY with the exact corners (like `cube` + transform, minus the
              rounding of centre +- half-size)
  disc     -> `disk` with an exact frame matrix [r*s, r*t, n, center]
  plane    -> a `disk` of radius S (a power of two >= 1000 x the scene's radius around the
              plane's point); analytic, so t and the hit point keep full float32 accuracy
  quadric  -> `cylinder` (axis-aligned circular cylinder clipped along its axis) or `sphere`;
              anything else is refused
Shape ids are `shape_NNN` with NNN = index in the scene file; `shape_index_of()` maps back.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np

from scenefmt import Scene, SceneError

NEAR_CLIP = 1e-6  # see README "near clip": tiny, and the remaining offset is added back
FAR_CLIP = 1e7
PLANE_MIN_FACTOR = 1000.0  # plane disk radius >= this x the scene radius around the plane


def shape_id(i: int) -> str:
    return f"shape_{i:03d}"


def shape_index_of(mitsuba_id: str) -> int:
    """Inverse of shape_id(): the index of the shape in our scene file."""
    if not mitsuba_id.startswith("shape_"):
        raise ValueError(f"unexpected Mitsuba shape id {mitsuba_id!r}")
    return int(mitsuba_id[len("shape_"):])


def rgb(v):
    return {"type": "rgb", "value": [float(x) for x in v]}


# ---------------------------------------------------------------------------------------------
# Geometry helpers (all in float64; one rounding to float32 happens inside Mitsuba / the PLY)
# ---------------------------------------------------------------------------------------------


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    if not n > 0:
        raise SceneError(f"zero-length vector {v.tolist()}")
    return v / n


def frame(n) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A right-handed orthonormal frame (s, t, n) with s x t = n.

    Axis-aligned normals get exact axis vectors (no rounding at all), so planes and discs
    facing along an axis are represented exactly in Mitsuba's float32 matrices.
    """
    n = unit(n)
    axes = np.eye(3)
    for k in range(3):
        if abs(abs(n[k]) - 1.0) == 0.0:  # n = +-e_k exactly
            s = axes[(k + 1) % 3] * 1.0
            t = np.cross(n, s)
            return s, t, n
    helper = axes[0] if abs(n[0]) < 0.9 else axes[1]
    s = unit(np.cross(helper, n))
    t = np.cross(n, s)
    return s, t, n


def matrix(cols, origin) -> list:
    """4x4 matrix (row-major nested list) with the given 3 columns and translation."""
    m = np.eye(4)
    for j, c in enumerate(cols):
        m[:3, j] = c
    m[:3, 3] = origin
    return m.tolist()


def write_ply(path: Path, vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """Binary little-endian PLY with float32 vertices and int32 triangle indices.

    Returns the float32 vertex array and int32 face array exactly as written, so that callers
    (Embree, the self-check) use the very same numbers Mitsuba loads.
    """
    v = np.asarray(vertices, dtype=np.float64).astype("<f4")
    f = np.asarray(faces, dtype="<i4")
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as out:
        out.write(header.encode("ascii"))
        out.write(v.tobytes())
        for tri in f:
            out.write(struct.pack("<B3i", 3, *(int(x) for x in tri)))
    return v.astype(np.float32), f.astype(np.int32)


def box_triangles(lo, hi):
    """12 triangles of an axis-aligned box, counter-clockwise seen from outside."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
         [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]]
    quads = [
        (0, 3, 2, 1),  # z = z0, normal -z
        (4, 5, 6, 7),  # z = z1, normal +z
        (0, 4, 7, 3),  # x = x0, normal -x
        (1, 2, 6, 5),  # x = x1, normal +x
        (0, 1, 5, 4),  # y = y0, normal -y
        (3, 7, 6, 2),  # y = y1, normal +y
    ]
    faces = []
    for a, b, c, d in quads:
        faces += [[a, b, c], [a, c, d]]
    return v, faces


def scene_radius_around(scene: Scene, p) -> float:
    """Largest distance from p to the camera, the lights and the shapes' defining points."""
    p = np.asarray(p, float)
    pts = [scene.camera["origin"], scene.camera["target"]]
    for l in scene.lights:
        if "position" in l:
            pts.append(l["position"])
    for i, s in enumerate(scene.shapes):
        t = s["type"]
        if t in ("sphere", "disc"):
            pts.append(s["center"])
        elif t == "triangle":
            pts += s["vertices"]
        elif t == "box":
            pts += [s["min"], s["max"]]
        elif t == "quadric":
            pts += [s["bounds"]["min"], s["bounds"]["max"]]
        elif t == "mesh":
            v = np.asarray(scene.meshes[i].vertices)
            pts += [v.min(axis=0), v.max(axis=0)]
    return max(1.0, max(float(np.linalg.norm(np.asarray(q, float) - p)) for q in pts))


# Mitsuba 3.9.1 offsets every spawned ray (shadow and bounce rays) along the normal by
# (1 + max|p|) * RayEpsilon, RayEpsilon = 2^-13 * 0.7324 = 8.94e-5 in float32 variants (measured
# with SurfaceInteraction.spawn_ray). Far from the origin this skips whole objects (8.9 units at
# |p| = 1e5), so its direct/path images there are not a ground truth.
MITSUBA_RAY_EPSILON = 8.940697e-5
MAX_SPAWN_OFFSET_FRACTION = 0.01  # of the camera-target distance


def max_abs_coordinate(scene: Scene) -> float:
    """Largest |coordinate| of the camera, the lights and the shapes' defining points."""
    m = max(abs(x) for k in ("origin", "target") for x in scene.camera[k])
    for l in scene.lights:
        if "position" in l:
            m = max(m, max(abs(x) for x in l["position"]))
    for i, s in enumerate(scene.shapes):
        t = s["type"]
        pts = {"sphere": [s.get("center")], "disc": [s.get("center")], "plane": [s.get("point")],
               "triangle": s.get("vertices"), "box": [s.get("min"), s.get("max")],
               "quadric": [s["bounds"]["min"], s["bounds"]["max"]] if t == "quadric" else None,
               "mesh": None}[t]
        if t == "mesh":
            m = max(m, float(np.max(np.abs(np.asarray(scene.meshes[i].vertices)))))
        else:
            m = max(m, max(abs(x) for p in pts for x in p))
    return m


def spawn_offset_problem(scene: Scene) -> str | None:
    """Why Mitsuba's shading (direct, path) cannot serve as a reference here, or None."""
    eps = (1 + max_abs_coordinate(scene)) * MITSUBA_RAY_EPSILON
    size = float(np.linalg.norm(np.asarray(scene.camera["target"], float)
                                - np.asarray(scene.camera["origin"], float)))
    if eps > MAX_SPAWN_OFFSET_FRACTION * size:
        return (f"Mitsuba offsets shadow/bounce rays by (1 + max|p|) * {MITSUBA_RAY_EPSILON:g} = "
                f"{eps:.3g} here, {eps / size:.1%} of the camera-target distance {size:.3g}: "
                "its shading would miss shadows, so no direct/path reference is written")
    return None


def plane_radius(scene: Scene, shape) -> float:
    """Radius S of the disk standing in for an infinite plane: a power of two (exact scaling)
    at least PLANE_MIN_FACTOR times the scene's radius around the plane's point."""
    r = scene_radius_around(scene, shape["point"]) * PLANE_MIN_FACTOR
    return float(2.0 ** math.ceil(math.log2(r)))


# ---------------------------------------------------------------------------------------------
# Quadrics: recognise the forms Mitsuba represents exactly
# ---------------------------------------------------------------------------------------------


def classify_quadric(coef, bounds, where: str) -> dict:
    """Return {'kind': 'sphere', center, radius, flip} or {'kind': 'cylinder', p0, p1, radius,
    flip}; raise SceneError for any other quadric.

    Q = Ax^2+By^2+Cz^2+Dxy+Exz+Fyz+Gx+Hy+Iz+J. Our normal is grad(Q)/|grad(Q)|, which points
    towards Q > 0: outward when the squared terms are positive, inward (flip_normals) when
    they are negative.
    """
    A, B, C, D, E, F, G, H, I, J = coef
    lo, hi = np.asarray(bounds["min"], float), np.asarray(bounds["max"], float)
    if D != 0 or E != 0 or F != 0:
        raise SceneError(f"{where}: quadric with cross terms (D, E, F != 0) has no exact Mitsuba "
                         "counterpart (only axis-aligned cylinders and spheres are supported)")
    sq = [A, B, C]
    lin = [G, H, I]

    # Sphere: A = B = C = a.
    if A == B == C and A != 0:
        a = A
        c = np.array([-g / (2 * a) for g in lin])
        r2 = float(c @ c - J / a)
        if not r2 > 0:
            raise SceneError(f"{where}: quadric sphere with non-positive radius^2 {r2}")
        r = math.sqrt(r2)
        if np.any(lo > c - r) or np.any(hi < c + r):
            raise SceneError(f"{where}: clipped sphere (bounds cut the sphere) has no exact "
                             "Mitsuba counterpart")
        return {"kind": "sphere", "center": c.tolist(), "radius": r, "flip": a < 0}

    # Cylinder: one squared coefficient zero (the axis k), the other two equal, no linear term
    # along the axis.
    zeros = [k for k in range(3) if sq[k] == 0]
    if len(zeros) == 1:
        k = zeros[0]
        u, v = [j for j in range(3) if j != k]
        a = sq[u]
        if sq[v] == a and a != 0 and lin[k] == 0:
            cu, cv = -lin[u] / (2 * a), -lin[v] / (2 * a)
            r2 = cu * cu + cv * cv - J / a
            if not r2 > 0:
                raise SceneError(f"{where}: quadric cylinder with non-positive radius^2 {r2}")
            r = math.sqrt(r2)
            if lo[u] > cu - r or hi[u] < cu + r or lo[v] > cv - r or hi[v] < cv + r:
                raise SceneError(f"{where}: bounds cut the cylinder along its circle; only "
                                 "clipping along the axis is representable (Mitsuba `cylinder`)")
            if not hi[k] > lo[k]:
                raise SceneError(f"{where}: cylinder bounds along its axis are empty")
            p0 = [0.0, 0.0, 0.0]
            p0[u], p0[v], p0[k] = cu, cv, lo[k]
            p1 = list(p0)
            p1[k] = hi[k]
            return {"kind": "cylinder", "p0": p0, "p1": p1, "radius": r, "flip": a < 0}

    raise SceneError(f"{where}: this quadric has no exact Mitsuba counterpart (supported: "
                     "A=B=C sphere, or axis-aligned circular cylinder clipped along its axis)")


# ---------------------------------------------------------------------------------------------
# The scene dictionary
# ---------------------------------------------------------------------------------------------


def sensor_dict(camera: dict, sampler: dict, near_clip: float = NEAR_CLIP) -> dict:
    """Pinhole camera: look_at(origin, target, up), fov across the width, box pixel filter."""
    return {
        "type": "perspective",
        "fov": float(camera["fov"]),
        "fov_axis": "x",
        "near_clip": near_clip,
        "far_clip": FAR_CLIP,
        "to_world": {"look_at": {"origin": camera["origin"], "target": camera["target"],
                                 "up": camera["up"]}},
        "sampler": sampler,
        "film": {
            "type": "hdrfilm",
            "width": camera["width"],
            "height": camera["height"],
            "rfilter": {"type": "box"},  # a sample counts for its own pixel only
            "pixel_format": "rgb",
            "component_format": "float32",
        },
    }


def bsdf_dict(name: str, m: dict, where: str) -> dict:
    t = m["type"]
    if t == "diffuse":
        return {"type": "diffuse", "reflectance": rgb(m["albedo"])}
    if t == "mirror":
        return {"type": "conductor", "material": "none",
                "specular_reflectance": rgb(m["reflectance"])}
    if t == "glass":
        return {"type": "dielectric", "int_ior": float(m["ior"]), "ext_ior": 1.0}
    if t in ("phong", "blinn_phong"):
        raise SceneError(f"{where}: material `{name}` is `{t}`, which has no Mitsuba "
                         "counterpart; reference scenes must not use it")
    raise SceneError(f"{where}: unknown material type {t!r}")


def build(scene: Scene, ply_dir: Path) -> tuple[dict, dict]:
    """Build the plain Mitsuba scene dictionary (without integrator and sensor).

    Returns (dict, info) where info holds, per shape index, how it was represented
    ('kind', the float32 triangles written to PLY for mesh-like shapes, the plane size, ...).
    """
    where0 = str(scene.path)
    d: dict = {"type": "scene"}
    info: dict = {"shapes": [], "notes": []}

    # Step 1: materials (refuse phong and blinn_phong anywhere in the file).
    for name, m in scene.materials.items():
        d[f"mat_{name}"] = bsdf_dict(name, m, f"{where0} [materials.{name}]")

    # Step 2: which shapes carry an area light.
    area = {l["shape"]: l for l in scene.lights if l["type"] == "area"}

    # Step 3: shapes, each with the id shape_NNN (NNN = index in our file).
    for i, s in enumerate(scene.shapes):
        where = f"{where0} [[shapes]] #{i}"
        t = s["type"]
        sd: dict
        si: dict = {"index": i, "type": t}
        if t == "sphere":
            sd = {"type": "sphere", "center": s["center"], "radius": s["radius"]}
            si["kind"] = "sphere"
        elif t == "disc":
            sv, tv, nv = frame(s["normal"])
            r = s["radius"]
            sd = {"type": "disk", "to_world": matrix([sv * r, tv * r, nv], s["center"])}
            si["kind"] = "disk"
        elif t == "plane":
            # An infinite plane -> a huge `disk` (analytic in Mitsuba, unlike `rectangle`,
            # which is a 2-triangle mesh whose barycentric hit points lose ~ulp(S) accuracy).
            S = plane_radius(scene, s)
            sv, tv, nv = frame(s["normal"])
            sd = {"type": "disk", "to_world": matrix([sv * S, tv * S, nv], s["point"])}
            si["kind"] = "disk"
            si["plane_radius"] = S
            info["notes"].append(f"shape {i} (plane) is a `disk` of radius {S:g} centred on its "
                                 "point (about 1000 x the scene's radius around that point)")
        elif t == "quadric":
            q = classify_quadric(s["coefficients"], s["bounds"], where)
            if q["kind"] == "sphere":
                sd = {"type": "sphere", "center": q["center"], "radius": q["radius"]}
            else:
                sd = {"type": "cylinder", "p0": q["p0"], "p1": q["p1"], "radius": q["radius"]}
            if q["flip"]:
                sd["flip_normals"] = True
            si["kind"] = q["kind"]
            si["quadric"] = q
        else:
            # Mesh-like shapes: our own triangles, written to a PLY in file order.
            if t == "triangle":
                verts, faces = s["vertices"], [[0, 1, 2]]
            elif t == "box":
                verts, faces = box_triangles(s["min"], s["max"])
            elif t == "mesh":
                m = scene.meshes[i]
                verts, faces = m.vertices, m.faces
            else:
                raise SceneError(f"{where}: unknown shape type {t!r}")
            ply = ply_dir / f"{shape_id(i)}.ply"
            v32, f32 = write_ply(ply, verts, faces)
            sd = {"type": "ply", "filename": str(ply), "face_normals": True}
            si["kind"] = "mesh"
            si["vertices"] = v32
            si["faces"] = f32
        sd["bsdf"] = {"type": "ref", "id": f"mat_{s['material']}"}
        if i in area:
            sd["emitter"] = {"type": "area", "radiance": rgb(area[i]["radiance"])}
        d[shape_id(i)] = sd
        info["shapes"].append(si)

    # Step 4: delta lights.
    for j, l in enumerate(scene.lights):
        if l["type"] == "point":
            d[f"light_{j:03d}"] = {"type": "point", "position": l["position"],
                                   "intensity": rgb(l["intensity"])}
        elif l["type"] == "directional":
            d[f"light_{j:03d}"] = {"type": "directional", "direction": l["direction"],
                                   "irradiance": rgb(l["irradiance"])}

    if scene.ambient is not None:
        info["notes"].append("top-level `ambient` ignored: it only affects raycheck's whitted "
                             "integrator, which has no Mitsuba counterpart")
    return d, info


def instantiate(plain: dict):
    """Copy of the plain dict with `to_world` entries turned into mi.ScalarTransform4f."""
    import mitsuba as mi

    def conv(key, v):
        if key == "to_world":
            if isinstance(v, dict) and "look_at" in v:
                return mi.ScalarTransform4f().look_at(**v["look_at"])
            return mi.ScalarTransform4f(v)
        if isinstance(v, dict):
            return {k: conv(k, x) for k, x in v.items()}
        return v

    return conv(None, plain)


def light_kinds(scene: Scene) -> set:
    return {l["type"] for l in scene.lights}


def all_triangles(scene: Scene) -> bool:
    """True when every shape is a triangle or a mesh (Embree applies)."""
    return bool(scene.shapes) and all(s["type"] in ("triangle", "mesh") for s in scene.shapes)
