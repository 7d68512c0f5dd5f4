"""raycheck and its peers side by side, in one run: Embree (through embreex) on the same mesh and
rays, Embree on the watertightness suite's rays, and Mitsuba 3 (scalar_rgb, llvm_ad_rgb) on the
same scenes. Prints ONE JSON document (stdout, or --out FILE); everything else goes to stderr.

    reference/.venv/bin/python reference/peers.py [--out FILE] [--quick] [--repeats N]
        [--only embree_rays,embree_leaks,precisions,memory,mitsuba] [--break-watertight]
        [--memory-meshes LEVELxCOPIES,...]

Run from anywhere; it works in the repository root. Expects the release `raycheck` binary (under
`$CARGO_TARGET_DIR`, default `target/`) and the
examples `peer_rays`, `export_watertight` to be buildable (`scripts/peers.sh` does the set-up:
system packages, the venv, the release build, Debian's libllvm19 for llvm_ad_rgb).

Sections (the schema the report reads):
  packages      versions of mitsuba, drjit, embreex, numpy, python
  commands      every command run, as a shell line (this script's own first)
  embree_rays   per mesh size: the bumpy sphere (raycheck::accel::scaling::standard_mesh) and its
                res² pixel-centre primary rays, written by `examples/peer_rays.rs` in float32 and
                timed there for raycheck's f32 BVH (watertight test, robust traversal, one thread,
                after the build); the same arrays are cast here with embreex's `run(o, d,
                output=1)` (a per-ray rtcIntersect1 loop in Cython, without the GIL) on a scene
                with RTC_SCENE_FLAG_NONE (`robust=False`) and on one with
                RTC_SCENE_FLAG_ROBUST (`robust=True`; NB: `EmbreeScene()`'s default in embreex 4.x
                is robust=True). One thread each (embreex's loop is single-threaded), best of
                --repeats, the scene committed (BVH built) by a one-ray cast beforehand; each
                repeat also runs peer_rays once more (raycheck's best pass of all its runs is
                kept), so the machine's speed changes touch both sides alike; wall
                clock, or with --clock cpu the tracing thread's CPU time (both on stderr).
                Hit masks are compared with raycheck's (stderr).
  embree_leaks  the rays of tests/watertight.rs's leak table (`examples/export_watertight.rs`:
                closed meshes, origins strictly inside, aims random/vertex/edge/grazing, scales
                10^±3, translations up to 1e8, all float32) cast through Embree in both modes,
                and raycheck's own f32 counts on the same rays (watertight, Möller–Trumbore).
                Every ray must hit: a miss is a leak.
  precisions    raycheck's own software precisions against f64 on the same scene: `raycheck
                render --precision P --threads 1` for f64, mp:53 and mp:256 (scenes/mesh.toml aov
                640x480, scenes/slide19.toml whitted 320x240; --quick a quarter of each side);
                render time of the pixel loop (the summary line), interleaved, best of --repeats.
  memory        peak RSS (the child's own, from wait4) and scene build time (the summary line's
                `build`) of f64 and mp:256 on one large mesh (`examples/make_mesh.rs` level 8:
                the 1.31M-triangle blob; --quick level 5, 20480 triangles), aov 64x64,
                --threads 2, interleaved, best of --repeats (the least peak and the least build);
                one row per --memory-meshes entry (9x2: two level-9 blobs, 10.5M triangles).
  mitsuba       `raycheck render --precision f32` against reference/time_mitsuba.py in each
                variant, same scene, integrator, spp and threads; wall time of the render alone
                (raycheck: its summary line, pixel loop after the BVH build; Mitsuba: mi.render +
                dr.eval + dr.sync_thread after a warm-up), interleaved per repeat, best of
                --repeats. llvm_ad_rgb is null when it cannot run (the reason on stderr).
"""
from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SECTIONS = ("embree_rays", "embree_leaks", "precisions", "memory", "mitsuba")
MITSUBA_SCENES = ("cornell_box", "glass", "slide19_path")
LEAK_MODES = ("embree-default", "embree-robust", "raycheck-watertight-f32",
              "raycheck-moller-trumbore-f32")


def log(msg: str) -> None:
    print(f"peers: {msg}", file=sys.stderr, flush=True)


class Runner:
    """Runs commands from the repository root and records each as a shell line."""

    def __init__(self):
        self.commands: list[str] = []

    def run(self, argv: list[str], env: dict | None = None, check: bool = True) -> subprocess.CompletedProcess:
        line = " ".join(shlex.quote(str(a)) for a in argv)
        if env:
            line = " ".join(f"{k}={shlex.quote(v)}" for k, v in env.items()) + " " + line
        self.commands.append(line)
        log(f"$ {line}")
        full_env = dict(os.environ, **(env or {}))
        p = subprocess.run([str(a) for a in argv], cwd=ROOT, env=full_env, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise RuntimeError(f"command failed ({p.returncode}): {line}\n{p.stderr[-2000:]}")
        return p


    def run_measured(self, argv: list[str]) -> tuple[str, float]:
        """Runs `argv` (recorded as `run` does) and returns its stdout and its own peak RSS in
        MB (wait4's rusage of that child alone)."""
        line = " ".join(shlex.quote(str(a)) for a in argv)
        self.commands.append(line)
        log(f"$ {line}")
        with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
            p = subprocess.Popen([str(a) for a in argv], cwd=ROOT, stdout=out, stderr=err)
            _, status, usage = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(status)
            out.seek(0)
            err.seek(0)
            stdout, stderr = out.read().decode(), err.read().decode()
        if p.returncode != 0:
            raise RuntimeError(f"command failed ({p.returncode}): {line}\n{stderr[-2000:]}")
        return stdout, usage.ru_maxrss / 1024.0


def packages() -> dict:
    v = importlib.metadata.version
    return {"mitsuba": v("mitsuba"), "drjit": v("drjit"), "embreex": v("embreex"),
            "numpy": v("numpy"), "python": platform.python_version()}


def example(name: str, args: list) -> list:
    return ["cargo", "run", "--release", "--quiet", "--example", name, "--", *args]


def last_json_line(text: str) -> dict:
    lines = [ln for ln in text.splitlines() if ln.strip().startswith("{")]
    if not lines:
        raise RuntimeError(f"no JSON line in output: {text[-500:]!r}")
    return json.loads(lines[-1])


# --------------------------------------------------------------------------------------------
# Embree on raycheck's mesh and rays
# --------------------------------------------------------------------------------------------


def embree_scene(vertices: np.ndarray, triangles: np.ndarray, robust: bool, device=None):
    """An embreex scene of one triangle mesh with the robust flag set as asked (explicitly: the
    constructor's default is robust=True)."""
    import embreex.mesh_construction as emc
    import embreex.rtcore_scene as ers
    es = ers.EmbreeScene(device, robust=robust) if device is not None else ers.EmbreeScene(robust=robust)
    emc.TriangleMesh(es, np.ascontiguousarray(vertices, np.float32),
                     np.ascontiguousarray(triangles, np.int32))
    return es


def embree_rays(run: Runner, sizes: list[int], res: int, repeats: int, clock: str, tmp: Path) -> list[dict]:
    rows = []
    for n in sizes:
        path = tmp / f"peer_rays_{n}.npz"
        p = run.run(example("peer_rays", ["--triangles", n, "--res", res, "--repeats", repeats,
                                          "--out", path]))
        rc = last_json_line(p.stdout)
        a = np.load(path)
        o, d = np.ascontiguousarray(a["origins"]), np.ascontiguousarray(a["directions"])
        scenes = {}
        for mode, robust in (("default", False), ("robust", True)):
            es = embree_scene(a["vertices"], a["triangles"], robust)
            t0 = time.perf_counter()
            es.run(o[:1], d[:1], output=1)  # commits the scene: the BVH build, not timed below
            scenes[mode] = (es, time.perf_counter() - t0)
        best = {m: float("inf") for m in scenes}
        best_cpu = dict(best)
        result = {}
        # Step: interleave the two modes and one more raycheck pass per repeat, so that a change
        # of the machine's speed affects all three alike (measured here: the same raycheck
        # binary ran at about 180 or about 285 ns a ray from one minute to the next, and a
        # ratio of passes made minutes apart moved with it). Wall clock and this thread's CPU
        # clock (embreex's loop runs in the calling thread); raycheck's best pass of all its
        # runs is kept.
        rc_runs = [rc]
        for _ in range(repeats):
            for mode, (es, _) in scenes.items():
                t0, c0 = time.perf_counter(), time.thread_time()
                result[mode] = es.run(o, d, output=1)
                best_cpu[mode] = min(best_cpu[mode], time.thread_time() - c0)
                best[mode] = min(best[mode], time.perf_counter() - t0)
            again = run.run(example("peer_rays", ["--triangles", n, "--res", res, "--repeats", 1,
                                                  "--out", tmp / f"peer_rays_{n}_again.npz"]))
            rc_runs.append(last_json_line(again.stdout))
        rc = dict(rc, trace_s=min(r["trace_s"] for r in rc_runs))
        if all(r.get("trace_cpu_s") for r in rc_runs):
            rc["trace_cpu_s"] = min(r["trace_cpu_s"] for r in rc_runs)
        rays = len(o)
        rc_hit = a["hit"].astype(bool)
        for mode in scenes:
            hit = result[mode]["geomID"] >= 0
            both = hit & rc_hit
            rel = np.abs(result[mode]["tfar"][both].astype(np.float64) - a["t"][both]) / a["t"][both]
            log(f"embree {mode} {rc['triangles']} tris: build {scenes[mode][1]:.3f} s, "
                f"{best[mode] / rays * 1e9:.1f} ns/ray wall, {best_cpu[mode] / rays * 1e9:.1f} ns/ray cpu, hits {int(hit.sum())} (raycheck "
                f"{int(rc_hit.sum())}), mask mismatches {int((hit != rc_hit).sum())}, "
                f"t rel diff median {np.median(rel):.2e} max {rel.max():.2e}")
        rc_cpu = rc.get("trace_cpu_s")
        log(f"raycheck f32 {rc['triangles']} tris: build {rc['build_s']:.3f} s, "
            f"{rc['trace_s'] / rays * 1e9:.1f} ns/ray wall, "
            + (f"{rc_cpu / rays * 1e9:.1f} ns/ray cpu" if rc_cpu else "no cpu clock"))
        if clock == "cpu":
            if not rc_cpu:
                raise RuntimeError("--clock cpu: peer_rays has no thread CPU clock on this system")
            best, rc_s = best_cpu, rc_cpu
        else:
            rc_s = rc["trace_s"]
        rows.append({
            "mesh": f"bumpy_sphere_{rc['triangles']}",
            "triangles": int(rc["triangles"]),
            "rays": int(rays),
            "threads": 1,
            "embree_default_mrays": round(rays / best["default"] / 1e6, 4),
            "embree_robust_mrays": round(rays / best["robust"] / 1e6, 4),
            "raycheck_f32_mrays": round(rays / rc_s / 1e6, 4),
        })
    return rows


# --------------------------------------------------------------------------------------------
# Embree on the watertightness suite's rays
# --------------------------------------------------------------------------------------------


def embree_misses(a, robust: bool) -> np.ndarray:
    """Per ray, True when Embree (one scene per mesh, the given mode) reports no hit."""
    import embreex.rtcore as rtc
    device = rtc.EmbreeDevice()
    vs, ts = a["vertex_start"], a["triangle_start"]
    o, d, ray_mesh = a["origins"], a["directions"], a["ray_mesh"]
    miss = np.zeros(len(o), bool)
    order = np.argsort(ray_mesh, kind="stable")
    bounds = np.searchsorted(ray_mesh[order], np.arange(len(vs)))
    for m in range(len(vs) - 1):
        idx = order[bounds[m]:bounds[m + 1]]
        if len(idx) == 0:
            continue
        es = embree_scene(a["vertices"][vs[m]:vs[m + 1]], a["triangles"][ts[m]:ts[m + 1]], robust, device)
        r = es.run(np.ascontiguousarray(o[idx]), np.ascontiguousarray(d[idx]), output=1)
        miss[idx] = r["geomID"] < 0
    return miss


def embree_leaks(run: Runner, rays: int, broken: bool, tmp: Path) -> list[dict]:
    path = tmp / "watertight.npz"
    args = ["--out", path, "--rays", rays] + (["--drop-hit-triangle"] if broken else [])
    run.run(example("export_watertight", args))
    a = np.load(path)
    misses = {
        "embree-default": embree_misses(a, robust=False),
        "embree-robust": embree_misses(a, robust=True),
        "raycheck-watertight-f32": a["miss_watertight_f32"].astype(bool),
        "raycheck-moller-trumbore-f32": a["miss_moller_trumbore_f32"].astype(bool),
    }
    aims = bytes(a["aim_names"]).decode().split(",")
    for mode, m in misses.items():
        per_aim = ", ".join(f"{name} {int(m[a['ray_aim'] == k].sum())}/{int((a['ray_aim'] == k).sum())}"
                            for k, name in enumerate(aims))
        log(f"leaks {mode}: {int(m.sum())}/{len(m)} ({per_aim})")
    return [{"mode": mode, "rays": int(len(m)), "misses": int(m.sum())} for mode, m in misses.items()]


# --------------------------------------------------------------------------------------------
# Mitsuba
# --------------------------------------------------------------------------------------------

SUMMARY_SECONDS = re.compile(r"([0-9.]+) s$")


def raycheck_binary():
    """The release `raycheck` binary cargo built: under `$CARGO_TARGET_DIR` when set (CI sets it;
    a relative value is taken from the repository root, as cargo does), else `target/`."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", "target"))
    if not target.is_absolute():
        target = ROOT / target
    return str(target / "release" / "raycheck")


def raycheck_render(run: Runner, scene: Path, spp: int, threads: int, out: Path) -> float:
    p = run.run([raycheck_binary(), "render", scene, "--integrator", "path", "--spp", spp,
                 "--precision", "f32", "--threads", threads, "-o", out])
    first = p.stdout.splitlines()[0] if p.stdout else ""
    m = SUMMARY_SECONDS.search(first.strip())
    if not m:
        raise RuntimeError(f"raycheck render: no time in its summary line {first!r}")
    return float(m.group(1))


SUMMARY_BUILD = re.compile(r"\(build ([0-9.]+) ms\)")
PRECISION_SCENES = (("scenes/mesh.toml", "aov", 640, 480), ("scenes/slide19.toml", "whitted", 320, 240))
PRECISIONS = {"f64": "f64_s", "mp:53": "mp53_s", "mp:256": "mp256_s"}


def raycheck_measured(run: Runner, argv: list) -> tuple[float, float, float]:
    """One `raycheck render` (argv after `render`): its render seconds and build seconds (from
    the summary line) and its peak RSS in MB."""
    out, rss = run.run_measured([raycheck_binary(), "render", *argv])
    first = out.splitlines()[0].strip() if out else ""
    m, b = SUMMARY_SECONDS.search(first), SUMMARY_BUILD.search(first)
    if not m or not b:
        raise RuntimeError(f"raycheck render: no time or build in its summary line {first!r}")
    return float(m.group(1)), float(b.group(1)) / 1e3, rss


def precisions(run: Runner, quick: bool, repeats: int, tmp: Path) -> list[dict]:
    rows = []
    for scene, integrator, w, h in PRECISION_SCENES:
        if quick:
            w, h = w // 4, h // 4
        best = {p: float("inf") for p in PRECISIONS}
        # Step: one run of each per repeat, interleaved, so the load affects all alike.
        for _ in range(repeats):
            for p in PRECISIONS:
                t, _, _ = raycheck_measured(run, [scene, "--integrator", integrator, "--precision", p,
                                                  "--width", w, "--height", h, "--threads", 1,
                                                  "-o", tmp / "p.npz"])
                best[p] = min(best[p], t)
        log(f"{scene} {integrator}: " + ", ".join(f"{p} {best[p]:.3f} s" for p in PRECISIONS))
        row = {"scene": scene, "integrator": integrator, "width": w, "height": h, "threads": 1}
        row.update({key: round(best[p], 4) for p, key in PRECISIONS.items()})
        rows.append(row)
    return rows


def memory(run: Runner, meshes: list[tuple[int, int]], repeats: int, tmp: Path) -> list[dict]:
    """One row per (level, copies): `copies` translated copies of the level-`level` blob in one
    scene (so 9x2 is 10.5M triangles)."""
    rows = []
    for level, copies in meshes:
        obj = tmp / f"blob{level}.obj"
        if not obj.exists():
            run.run(example("make_mesh", [obj, level]))
        triangles = copies * sum(1 for ln in obj.open() if ln.startswith("f "))
        # The copies side by side along x, 2.5 apart (the blob's radius is about 1); the camera
        # backs off with the row's width so that every copy is in view.
        centre = 1.25 * (copies - 1)
        shapes = "".join(f"""
[[shapes]]
type = "mesh"
file = "{obj}"
translate = [{2.5 * k}, 0.0, 0.0]
material = "clay"
""" for k in range(copies))
        scene = tmp / f"memory_{level}x{copies}.toml"
        scene.write_text(f"""[camera]
origin = [{centre}, 0.4, {3.2 * copies}]
target = [{centre}, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov = 40
width = 64
height = 64

[materials.clay]
type = "diffuse"
albedo = [0.7, 0.55, 0.4]
{shapes}""")
        best = {p: (float("inf"), float("inf")) for p in ("f64", "mp:256")}
        for _ in range(repeats):
            for p in best:
                _, build, rss = raycheck_measured(run, [scene, "--integrator", "aov", "--precision", p,
                                                        "--threads", 2, "-o", tmp / "m.npz"])
                best[p] = (min(best[p][0], rss), min(best[p][1], build))
        log(f"memory, {triangles} triangles: f64 {best['f64'][0]:.0f} MB / {best['f64'][1]:.2f} s build, "
            f"mp:256 {best['mp:256'][0]:.0f} MB / {best['mp:256'][1]:.2f} s build")
        name = f"blob level {level}" + (f" x{copies}" if copies > 1 else "")
        rows.append({"mesh": name, "triangles": triangles, "width": 64, "height": 64, "threads": 2,
                     "f64_rss_mb": round(best["f64"][0], 1), "mp256_rss_mb": round(best["mp:256"][0], 1),
                     "f64_build_s": round(best["f64"][1], 4), "mp256_build_s": round(best["mp:256"][1], 4)})
    return rows


def memory_meshes(spec: str) -> list[tuple[int, int]]:
    """`--memory-meshes`: comma-separated LEVELxCOPIES (or LEVEL for one copy)."""
    out = []
    for item in spec.split(","):
        level, _, copies = item.strip().partition("x")
        if not level.isdigit() or not (copies or "1").isdigit() or int(copies or 1) < 1:
            raise argparse.ArgumentTypeError(f"--memory-meshes: {item!r} is not LEVEL or LEVELxCOPIES")
        out.append((int(level), int(copies or 1)))
    return out


def python_command() -> str:
    """This interpreter, relative to the repository root when it lives there (the venv)."""
    exe = Path(sys.executable).absolute()
    try:
        return str(exe.relative_to(ROOT))
    except ValueError:
        return str(exe)


def failure_reason(p: subprocess.CompletedProcess) -> str:
    """One line saying why a command failed: its first error line (an exception's message, or
    LLVM's `LLVM ERROR: ...` before an abort), else its last line, with the exit status."""
    lines = [ln.strip() for ln in p.stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if re.match(r"^(\w+Error|LLVM ERROR)\b", ln)]
    why = errors[0] if errors else (lines[-1] if lines else "no message")
    return f"{why} (exit status {p.returncode})"


def mitsuba_time(run: Runner, scene: Path, spp: int, threads: int, variant: str) -> tuple[float | None, str]:
    env = None
    if variant.startswith("llvm"):
        # The LLVM library time_mitsuba.py would pick, passed explicitly so the recorded
        # command says which one ran.
        sys.path.insert(0, str(HERE))
        from time_mitsuba import LLVM_CANDIDATES, llvm_library
        lib = llvm_library()
        if lib is None:
            return None, f"no LLVM library for drjit (install libllvm19; tried {', '.join(LLVM_CANDIDATES)})"
        env = {"DRJIT_LIBLLVM_PATH": lib}
    p = run.run([python_command(), "reference/time_mitsuba.py", scene, "--integrator", "path",
                 "--spp", spp, "--threads", threads, "--variant", variant, "--json"], env=env, check=False)
    if p.returncode != 0:
        return None, failure_reason(p)
    r = last_json_line(p.stdout)
    if r["threads"] != threads:
        return None, f"Mitsuba ran {r['threads']} threads, not {threads}"
    return float(r["best_s"]), ""


def mitsuba(run: Runner, spp: int, threads: int, repeats: int, tmp: Path) -> list[dict]:
    rows = []
    for name in MITSUBA_SCENES:
        scene = Path("reference/scenes") / f"{name}.toml"
        best = {"raycheck": float("inf"), "scalar_rgb": float("inf"), "llvm_ad_rgb": float("inf")}
        llvm_reason = ""
        # Step: one run of each per repeat, interleaved, so the load affects all three alike.
        for _ in range(repeats):
            best["raycheck"] = min(best["raycheck"], raycheck_render(run, scene, spp, threads, tmp / "r.exr"))
            for variant in ("scalar_rgb", "llvm_ad_rgb"):
                if variant == "llvm_ad_rgb" and llvm_reason:
                    continue
                t, why = mitsuba_time(run, scene, spp, threads, variant)
                if t is None:
                    if variant == "scalar_rgb":
                        raise RuntimeError(f"scalar_rgb failed on {name}: {why}")
                    llvm_reason = why
                    log(f"llvm_ad_rgb on {name}: null ({why})")
                else:
                    best[variant] = min(best[variant], t)
        llvm_text = "null" if llvm_reason else f"{best['llvm_ad_rgb']:.3f} s"
        log(f"{name}: raycheck {best['raycheck']:.3f} s, scalar_rgb {best['scalar_rgb']:.3f} s, "
            f"llvm_ad_rgb {llvm_text}")
        rows.append({"scene": name, "integrator": "path", "spp": spp, "threads": threads,
                     "scalar_rgb_s": round(best["scalar_rgb"], 4),
                     "llvm_ad_rgb_s": None if llvm_reason else round(best["llvm_ad_rgb"], 4),
                     "raycheck_s": round(best["raycheck"], 4)})
    return rows


# --------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, help="write the JSON here instead of stdout")
    ap.add_argument("--quick", action="store_true",
                    help="small run: 10k and 100k triangles at 128², 120 leak rays, 16 spp, 1 repeat")
    ap.add_argument("--repeats", type=int, help="timing repeats, best kept (default 3; --quick 1)")
    ap.add_argument("--only", default=",".join(SECTIONS),
                    help=f"comma-separated sections to run (of {','.join(SECTIONS)}); others are []")
    ap.add_argument("--break-watertight", action="store_true",
                    help="the broken variant: remove from each mesh the triangle its ray leaves through")
    ap.add_argument("--sizes", help="triangle counts of the bumpy spheres (default 10000,1000000)")
    ap.add_argument("--res", type=int, help="image side of the primary rays (default 512)")
    ap.add_argument("--leak-rays", type=int, help="watertight rays (default 600, the suite's)")
    ap.add_argument("--spp", type=int, help="Mitsuba/raycheck samples per pixel (default 256)")
    ap.add_argument("--threads", type=int, default=2, help="threads of the render timings")
    ap.add_argument("--memory-meshes", type=memory_meshes,
                    help="memory: comma-separated LEVELxCOPIES, COPIES translated copies of the "
                         "make_mesh blob of that level in one scene (default 8x1, --quick 5x1; "
                         "9x2 is the 10.5M-triangle scene)")
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                    help="embree_rays: wall clock (default) or the tracing thread's CPU time, "
                         "which a loaded machine disturbs less (both are logged on stderr)")
    args = ap.parse_args(argv)
    quick = args.quick
    repeats = args.repeats or (1 if quick else 3)
    sizes = [int(s) for s in (args.sizes or ("10000,100000" if quick else "10000,1000000")).split(",")]
    res = args.res or (128 if quick else 512)
    leak_rays = args.leak_rays or (120 if quick else 600)
    spp = args.spp or (16 if quick else 256)
    only = [s for s in args.only.split(",") if s]
    unknown = [s for s in only if s not in SECTIONS]
    if unknown:
        ap.error(f"--only: unknown section(s) {unknown}; expected some of {list(SECTIONS)}")

    run = Runner()
    run.commands.append(" ".join(shlex.quote(a) for a in
                                 ["reference/.venv/bin/python", "reference/peers.py", *(argv or sys.argv[1:])]))
    log(f"load at start: {os.getloadavg()}")
    doc = {"kind": "peers", "packages": packages(), "commands": run.commands,
           "embree_rays": [], "embree_leaks": [], "precisions": [], "memory": [], "mitsuba": []}
    with tempfile.TemporaryDirectory(prefix="raycheck_peers_") as tmp:
        tmp = Path(tmp)
        if "embree_rays" in only:
            doc["embree_rays"] = embree_rays(run, sizes, res, repeats, args.clock, tmp)
        if "embree_leaks" in only:
            doc["embree_leaks"] = embree_leaks(run, leak_rays, args.break_watertight, tmp)
        if "precisions" in only:
            doc["precisions"] = precisions(run, quick, repeats, tmp)
        if "memory" in only:
            doc["memory"] = memory(run, args.memory_meshes or [(5 if quick else 8, 1)], repeats, tmp)
        if "mitsuba" in only:
            doc["mitsuba"] = mitsuba(run, spp, args.threads, repeats, tmp)
    log(f"load at end: {os.getloadavg()}")
    text = json.dumps(doc, indent=2)
    if args.out:
        args.out.write_text(text + "\n")
        log(f"wrote {args.out}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
