"""What decides the bits of a regenerated reference: the machine, as the generator saw it.

Embree (inside embreex, and Mitsuba's own copy inside scalar_rgb) picks its kernels by the CPU's
vector ISA at run time, and its reciprocal (`rcp`: rcpps or rcp14 plus one Newton step) is an
implementation-defined approximation, so mesh hits can differ by a few f32 ulps between CPUs.
`describe()` records everything that can decide those bits, for `meta.json`:

  cpu       /proc/cpuinfo as the kernel reports it (model name, vendor, family/model/stepping,
            logical and physical cores, the ISA flags that matter)
  cpuid     the ISA features the process itself sees through CPUID (numpy's runtime dispatch
            table); under an emulator (qemu-user) this differs from /proc/cpuinfo, which then
            shows the host
  embree    the ISA each Embree copy selects, read from Embree's own verbose report of a device
            created exactly as its user creates it (embreex: default config; Mitsuba: default ISA)
  os, python, packages
"""

from __future__ import annotations

import ctypes
import glob
import importlib.metadata
import os
import platform
import re
import sys
import tempfile

# The ISA flags that select Embree's / drjit's kernels (names as in /proc/cpuinfo).
ISA_FLAGS = ("sse4_1", "sse4_2", "avx", "f16c", "fma", "avx2", "avx512f", "avx512dq", "avx512cd",
             "avx512bw", "avx512vl", "avx512ifma", "avx512vbmi", "avx512_fp16")
PACKAGES = ("mitsuba", "drjit", "embreex", "numpy")


def _cpuinfo() -> dict:
    """The first processor block of /proc/cpuinfo plus the core counts."""
    out = {"logical_cpus": os.cpu_count()}
    try:
        text = open("/proc/cpuinfo", encoding="utf-8").read()
    except OSError as e:
        out["error"] = f"/proc/cpuinfo: {e}"
        return out
    first = text.split("\n\n")[0]
    kv = {}
    for line in first.splitlines():
        if ":" in line:
            k, v = line.split(":", 1)
            kv[k.strip()] = v.strip()
    for key, name in (("model name", "model_name"), ("vendor_id", "vendor"),
                      ("cpu family", "family"), ("model", "model"), ("stepping", "stepping"),
                      ("microcode", "microcode"), ("cpu cores", "cores_per_socket")):
        if key in kv:
            out[name] = kv[key]
    out["physical_ids"] = len(set(re.findall(r"^physical id\s*:\s*(\d+)", text, re.M))) or None
    flags = set(kv.get("flags", "").split())
    out["isa_flags"] = [f for f in ISA_FLAGS if f in flags]
    out["hypervisor"] = "hypervisor" in flags
    return out


def _cpuid_features() -> list:
    """The features this process sees through CPUID (numpy's runtime dispatch table)."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as feats
    keep = ("SSE41", "SSE42", "POPCNT", "AVX", "F16C", "FMA3", "AVX2", "AVX512F", "AVX512CD",
            "AVX512_SKX", "AVX512_ICL", "AVX512_SPR", "AVX512FP16")
    return [k for k in keep if feats.get(k)]


def _capture_fd1(fn):
    """Run fn() and return what C code wrote to file descriptor 1 meanwhile (Embree prints its
    verbose report with std::cout)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            fn()
        finally:
            libc = ctypes.CDLL(None)
            libc.fflush(None)  # std::cout shares stdout's buffer with stdio
            os.dup2(saved, 1)
            os.close(saved)
        tmp.seek(0)
        return tmp.read().decode("utf-8", "replace")


def _embree_report(lib_path: str, new_device: str, release: str, cfg: bytes) -> dict:
    """Create one Embree device with `verbose=1` and parse the ISA lines of its report."""
    lib = ctypes.CDLL(lib_path)
    new = getattr(lib, new_device)
    new.restype = ctypes.c_void_p
    new.argtypes = [ctypes.c_char_p]
    rel = getattr(lib, release)
    rel.argtypes = [ctypes.c_void_p]
    dev = []
    text = _capture_fd1(lambda: dev.append(new(cfg)))
    if dev and dev[0]:
        rel(dev[0])
    out = {"library": os.path.basename(lib_path)}
    m = re.search(r"Embree Ray Tracing Kernels (\S+)", text)
    out["version"] = m.group(1) if m else None
    # The report has "ISA" twice: the CPU's (under "CPU") and the selected one (under "Config").
    isas = re.findall(r"^\s+ISA\s*:\s*(.*?)\s*$", text, re.M)
    targets = re.findall(r"^\s+Targets\s*:\s*(.*?)\s*(?:\(supported\))?\s*$", text, re.M)
    if len(isas) >= 2:
        out["cpu_isa"], out["selected_isa"] = isas[0], isas[1]
        sel = isas[1].split()
        # The widest kernel family the selected ISA enables (Embree's avx512/avx2/avx/sse4.2/
        # sse2 code paths).
        out["kernels"] = next((name for flag, name in (("AVX512F", "AVX512"), ("AVX2", "AVX2"),
                                                       ("AVX", "AVX"), ("SSE4.2", "SSE4.2"))
                               if flag in sel), "SSE2")
    if targets:
        out["targets"] = targets[-1]
    if not isas:
        out["error"] = "no verbose report from Embree"
    return out


def embree_isa() -> dict:
    """The ISA that each bundled Embree selects on this machine."""
    out = {}
    try:
        import embreex

        libs = glob.glob(os.path.join(os.path.dirname(embreex.__file__), os.pardir,
                                      "embreex.libs", "libembree4*"))
        if libs:
            # embreex creates its device with rtcNewDevice(NULL): the default ISA selection.
            out["embreex"] = _embree_report(os.path.realpath(libs[0]), "rtcNewDevice",
                                            "rtcReleaseDevice", b"verbose=1")
    except Exception as e:  # noqa: BLE001 - a description must not stop the generator
        out["embreex"] = {"error": repr(e)}
    try:
        import mitsuba

        libs = glob.glob(os.path.join(os.path.dirname(mitsuba.__file__), "libembree3*.so*"))
        if libs:
            # Mitsuba's copy exports its C API inside namespace `mitsuba` (C++ names); Mitsuba
            # passes only threads=N,user_threads=N, so the ISA is the default selection.
            out["mitsuba"] = _embree_report(libs[0], "_ZN7mitsuba12rtcNewDeviceEPKc",
                                            "_ZN7mitsuba16rtcReleaseDeviceEPNS_11RTCDeviceTyE",
                                            b"verbose=1")
    except Exception as e:  # noqa: BLE001
        out["mitsuba"] = {"error": repr(e)}
    return out


def describe() -> dict:
    """Everything recorded about the machine (see the module docstring)."""
    u = platform.uname()
    pk = {}
    for p in PACKAGES:
        try:
            pk[p] = importlib.metadata.version(p)
        except importlib.metadata.PackageNotFoundError:
            pk[p] = None
    return {
        "cpu": _cpuinfo(),
        "cpuid": _cpuid_features(),
        "embree": embree_isa(),
        "os": {"system": u.system, "kernel": u.release, "machine": u.machine,
               "libc": " ".join(platform.libc_ver())},
        "python": platform.python_version(),
        "packages": pk,
        "preload": os.environ.get("LD_PRELOAD"),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(describe(), indent=1))
