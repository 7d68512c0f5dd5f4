"""A tiny float64 ray caster for our scene format, independent of Mitsuba and Embree.

Used by selfcheck.py to confirm that the references show the scene the TOML describes: the
camera convention, every shape's position and orientation, and direct lighting from delta
lights. Vectorised over rays with numpy; meshes are brute force (fine for a few thousand
triangles). Not a renderer: no acceleration structure, no precision claims beyond float64.
"""

from __future__ import annotations

import math

import numpy as np

from scenefmt import Scene

INF = np.inf


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def camera_rays(cam: dict):
    """Origins (3,) and unit directions (H, W, 3) of our pinhole at the pixel centres."""
    w, h = cam["width"], cam["height"]
    o, t, up = (np.asarray(cam[k], float) for k in ("origin", "target", "up"))
    f = unit(t - o)
    r = unit(np.cross(f, up))
    u = np.cross(r, f)
    th = math.tan(math.radians(cam["fov"]) / 2)
    fx = (np.arange(w) + 0.5) / w
    fy = (np.arange(h) + 0.5) / h
    sx = (2 * fx - 1) * th
    sy = (1 - 2 * fy) * th * h / w
    d = f + sx[None, :, None] * r + sy[:, None, None] * u
    return o, unit(d)


# ---------------------------------------------------------------------------------------------
# Per-shape intersection: returns (t, prim) arrays, t = inf on a miss (hits need t > tmin)
# ---------------------------------------------------------------------------------------------


def _sphere(c, r, O, D, tmin):
    oc = O - c
    b = np.einsum("ij,ij->i", oc, D)
    # Haines et al.: discriminant r^2 - |oc - (oc.d) d|^2, stable root selection
    f = oc - b[:, None] * D
    disc = r * r - np.einsum("ij,ij->i", f, f)
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    cc = np.einsum("ij,ij->i", oc, oc) - r * r
    q = -b - np.copysign(sq, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = cc / q, q
    lo, hi = np.minimum(t0, t1), np.maximum(t0, t1)
    t = np.where(lo > tmin, lo, np.where(hi > tmin, hi, INF))
    return np.where(ok, t, INF)


def _plane(p, n, O, D, tmin):
    den = D @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((p - O) @ n) / den
    return np.where(np.isfinite(t) & (t > tmin), t, INF)


def _triangles(V, F, O, D, tmin, chunk=256):
    """Moller-Trumbore in float64, brute force; returns (t, prim)."""
    v0, v1, v2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    e1, e2 = v1 - v0, v2 - v0
    tbest = np.full(len(O), INF)
    pbest = np.full(len(O), -1)
    for s in range(0, len(O), chunk):
        o, d = O[s:s + chunk, None, :], D[s:s + chunk, None, :]
        pv = np.cross(d, e2[None])
        det = np.einsum("rfk,fk->rf", pv, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            tv = o - v0[None]
            u = np.einsum("rfk,rfk->rf", tv, pv) * inv
            qv = np.cross(tv, e1[None])
            v = np.einsum("rfk,rk->rf", qv, d[:, 0]) * inv
            t = np.einsum("rfk,fk->rf", qv, e2) * inv
        ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > tmin)
        t = np.where(ok, t, INF)
        k = np.argmin(t, axis=1)
        tk = t[np.arange(len(k)), k]
        tbest[s:s + chunk] = tk
        pbest[s:s + chunk] = np.where(np.isfinite(tk), k, -1)
    return tbest, pbest


def _box(lo, hi, O, D, tmin):
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / D
        ta, tb = (lo - O) * inv, (hi - O) * inv
    tn = np.nanmax(np.minimum(ta, tb), axis=1)
    tf = np.nanmin(np.maximum(ta, tb), axis=1)
    t = np.where(tn > tmin, tn, tf)
    return np.where((tn <= tf) & (t > tmin), t, INF)


def quadric_eval(c, P):
    A, B, C, D, E, F, G, H, I, J = c
    x, y, z = P[..., 0], P[..., 1], P[..., 2]
    return A * x * x + B * y * y + C * z * z + D * x * y + E * x * z + F * y * z + G * x + H * y + I * z + J


def quadric_grad(c, P):
    A, B, C, D, E, F, G, H, I, J = c
    x, y, z = P[..., 0], P[..., 1], P[..., 2]
    return np.stack([2 * A * x + D * y + E * z + G, 2 * B * y + D * x + F * z + H,
                     2 * C * z + E * x + F * y + I], axis=-1)


def _quadric(c, lo, hi, O, D, tmin):
    A, B, C, Dc, E, F, G, H, I, J = c
    dx, dy, dz = D[:, 0], D[:, 1], D[:, 2]
    ox, oy, oz = O[:, 0], O[:, 1], O[:, 2]
    a = A * dx * dx + B * dy * dy + C * dz * dz + Dc * dx * dy + E * dx * dz + F * dy * dz
    b = (2 * (A * ox * dx + B * oy * dy + C * oz * dz) + Dc * (ox * dy + oy * dx)
         + E * (ox * dz + oz * dx) + F * (oy * dz + oz * dy) + G * dx + H * dy + I * dz)
    cc = quadric_eval(c, O)
    disc = b * b - 4 * a * cc
    sq = np.sqrt(np.maximum(disc, 0.0))
    q = -0.5 * (b + np.copysign(sq, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        r0, r1 = q / a, cc / q
    roots = np.sort(np.stack([r0, r1], axis=1), axis=1)
    t = np.full(len(O), INF)
    eps = 1e-9 * (1 + np.max(np.abs(np.concatenate([lo, hi]))))
    for k in (1, 0):  # nearer root wins, so assign it last
        tk = roots[:, k]
        P = O + tk[:, None] * D
        inside = np.all((P >= lo - eps) & (P <= hi + eps), axis=1)
        ok = (disc >= 0) & np.isfinite(tk) & (tk > tmin) & inside
        t = np.where(ok & (tk < t), tk, t)
    return t


def intersect_all(scene: Scene, O, D, tmin=1e-9):
    """Nearest hit over all shapes: (t, shape, prim); misses have t = inf, shape = prim = -1."""
    n = len(O)
    tbest = np.full(n, INF)
    sbest = np.full(n, -1)
    pbest = np.full(n, -1)
    for i, s in enumerate(scene.shapes):
        prim = np.zeros(n, int)
        ty = s["type"]
        if ty == "sphere":
            t = _sphere(np.asarray(s["center"]), s["radius"], O, D, tmin)
        elif ty == "plane":
            t = _plane(np.asarray(s["point"]), unit(s["normal"]), O, D, tmin)
        elif ty == "disc":
            c, nn = np.asarray(s["center"]), unit(s["normal"])
            t = _plane(c, nn, O, D, tmin)
            P = O + np.where(np.isfinite(t), t, 0)[:, None] * D
            t = np.where(np.linalg.norm(P - c, axis=1) <= s["radius"], t, INF)
        elif ty == "box":
            t = _box(np.asarray(s["min"]), np.asarray(s["max"]), O, D, tmin)
        elif ty == "quadric":
            t = _quadric(s["coefficients"], np.asarray(s["bounds"]["min"]),
                         np.asarray(s["bounds"]["max"]), O, D, tmin)
        elif ty in ("triangle", "mesh"):
            if ty == "triangle":
                V, F = np.asarray(s["vertices"], float), np.array([[0, 1, 2]])
            else:
                V, F = np.asarray(scene.meshes[i].vertices), np.asarray(scene.meshes[i].faces)
            t, prim = _triangles(V, F, O, D, tmin)
            if ty == "triangle":
                prim = np.where(np.isfinite(t), 0, -1)
        else:
            raise ValueError(ty)
        better = t < tbest
        tbest = np.where(better, t, tbest)
        sbest = np.where(better, i, sbest)
        pbest = np.where(better, prim, pbest)
    return tbest, sbest, pbest


def normal_at(scene: Scene, shape: int, prim: int, P):
    """Our geometric normal at P on shape (prim for meshes)."""
    s = scene.shapes[shape]
    ty = s["type"]
    if ty == "sphere":
        return unit(P - np.asarray(s["center"]))
    if ty in ("plane", "disc"):
        return unit(s["normal"])
    if ty == "quadric":
        return unit(quadric_grad(s["coefficients"], P))
    if ty == "box":
        lo, hi = np.asarray(s["min"]), np.asarray(s["max"])
        dist = np.concatenate([np.abs(P - lo), np.abs(P - hi)])
        k = int(np.argmin(dist))
        n = np.zeros(3)
        n[k % 3] = -1.0 if k < 3 else 1.0
        return n
    if ty == "triangle":
        V = np.asarray(s["vertices"], float)
    else:
        m = scene.meshes[shape]
        V = np.asarray(m.vertices)[np.asarray(m.faces[prim])]
    return unit(np.cross(V[1] - V[0], V[2] - V[0]))
