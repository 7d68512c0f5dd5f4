#!/usr/bin/env python3
"""Soak summaries (scripts/soak.sh): writes one shard's JSON from its logs, or merges shards.

  soak_merge.py --shard-summary WORKDIR OUT.json --shards N --shard I --seed S ...
  soak_merge.py shard1.json shard2.json ...      # sums them; exit 1 if any shard failed
"""
import argparse
import json
import os
import re
import sys


def suite_results(work):
    """Per suite: passed, failed, the failing tests' names, exit code, seconds."""
    out = {}
    path = os.path.join(work, "suites.txt")
    if not os.path.exists(path):
        return out
    for line in open(path):
        name, rc, secs = line.split()
        log = open(os.path.join(work, f"suite-{name}.log"), errors="replace").read()
        passed = failed = 0
        # One `test result:` line per test binary (here one, the suite).
        for m in re.finditer(r"test result: \w+\. (\d+) passed; (\d+) failed", log):
            passed += int(m.group(1))
            failed += int(m.group(2))
        # The names cargo lists under the last `failures:` header, indented by four spaces.
        names = []
        blocks = log.split("\nfailures:\n")
        if len(blocks) > 1:
            names = [l.strip() for l in blocks[-1].splitlines() if l.startswith("    ")]
        rc = int(rc)
        if rc != 0 and failed == 0:
            failed = 1  # did not build or crashed before a result line: count the suite as failed
            names = names or [f"{name} (exit {rc}, see its log)"]
        out[name] = {"passed": passed, "failed": failed, "failures": names,
                     "exit": rc, "seconds": int(secs)}
    return out


def probe_results(work):
    """Per probe row key `magnitude:formulation/precision/offset`: the counts to sum."""
    out = {}
    for f in sorted(os.listdir(work)):
        m = re.fullmatch(r"probe-(.+)\.json", f)
        if not m:
            continue
        for r in json.load(open(os.path.join(work, f)))["rows"]:
            out[f"{m.group(1)}:{r['key']}"] = {
                k: r.get(k) or 0
                for k in ("queries", "hits", "false_hits", "false_misses",
                          "bound_violations", "bounds_checked", "spawned", "rehits")
            }
    failed = []
    p = os.path.join(work, "probe-failed.txt")
    if os.path.exists(p):
        failed = [l.strip() for l in open(p)]
    return out, failed


def fuzz_results(work):
    out = {}
    path = os.path.join(work, "fuzz.txt")
    if not os.path.exists(path):
        return out
    for line in open(path):
        t, rc = line.split()
        log = open(os.path.join(work, f"fuzz-{t}.log"), errors="replace").read()
        execs = re.findall(r"stat::number_of_executed_units: *(\d+)", log)
        before = set(open(os.path.join(work, f"fuzz-{t}.before")).read().split())
        after = set(open(os.path.join(work, f"fuzz-{t}.after")).read().split())
        new = sorted(f"fuzz/artifacts/{t}/{a}" for a in after - before)
        crashed = int(rc) != 0 or bool(new)
        out[t] = {"executions": int(execs[-1]) if execs else 0,
                  "crashes": int(crashed), "artifacts": new, "exit": int(rc)}
    return out


def shard_failed(s):
    return (any(v["failed"] for v in s["suites"].values())
            or any(v["bound_violations"] for v in s["probe"].values())
            or bool(s["probe_failed"])
            or any(v["crashes"] for v in s["fuzz"].values()))


def shard_summary(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--shard-summary", nargs=2, metavar=("WORK", "OUT"), required=True)
    for a in ("--shards", "--shard", "--seed", "--shard-seed", "--cases", "--fuzz-seconds", "--seconds"):
        ap.add_argument(a, type=int, required=True)
    ap.add_argument("--only", required=True)
    a = ap.parse_args(argv)
    work, out = a.shard_summary
    probe, probe_failed = probe_results(work)
    s = {"shards": a.shards, "shard": a.shard, "seed": a.seed, "shard_seed": a.shard_seed,
         "cases": a.cases, "fuzz_seconds": a.fuzz_seconds, "parts": a.only.split(","),
         "seconds": a.seconds, "logs": work, "suites": suite_results(work), "probe": probe,
         "probe_failed": probe_failed, "fuzz": fuzz_results(work)}
    s["failed"] = shard_failed(s)
    with open(out, "w") as f:
        json.dump(s, f, indent=1)
    print(report([s]))
    print(f"soak: wrote {out}", file=sys.stderr)
    return 1 if s["failed"] else 0


def totals(shards):
    t = {"suites": {}, "probe": {}, "fuzz": {}}
    for s in shards:
        for part in ("suites", "probe", "fuzz"):
            for k, v in s[part].items():
                acc = t[part].setdefault(k, {})
                for f, x in v.items():
                    if isinstance(x, bool) or not isinstance(x, (int, list)):
                        continue
                    acc[f] = acc.get(f, [] if isinstance(x, list) else 0) + x
    return t


def report(shards):
    t = totals(shards)
    lines = [f"soak: {len(shards)} shard(s), seed {shards[0]['seed']}, {shards[0]['cases']} cases, "
             f"{sum(s['seconds'] for s in shards)} s of shard time"]
    for k, v in sorted(t["suites"].items()):
        lines.append(f"  suite {k}: {v['passed']} passed, {v['failed']} failed"
                     + (f" ({', '.join(v['failures'])})" if v["failures"] else ""))
    if t["probe"]:
        q = sum(v["queries"] for v in t["probe"].values())
        bv = sum(v["bound_violations"] for v in t["probe"].values())
        bc = sum(v["bounds_checked"] for v in t["probe"].values())
        lines.append(f"  probe: {len(t['probe'])} rows, {q} queries, bound violations {bv}/{bc}")
        for k, v in sorted(t["probe"].items()):
            if v["bound_violations"]:
                lines.append(f"    {k}: {v['bound_violations']} bound violations")
    for k, v in sorted(t["fuzz"].items()):
        lines.append(f"  fuzz {k}: {v['executions']} executions, {v['crashes']} crash(es)"
                     + (f" {v['artifacts']}" if v["artifacts"] else ""))
    failed = [s["shard"] for s in shards if s["failed"]]
    lines.append("soak: FAIL in shard(s) " + ", ".join(map(str, failed)) if failed else "soak: OK")
    return "\n".join(lines)


def merge(files):
    shards = []
    for f in files:
        try:
            shards.append(json.load(open(f)))
        except (OSError, ValueError) as e:
            print(f"soak: {f}: {e}", file=sys.stderr)
            return 2
    first = shards[0]
    for f, s in zip(files, shards):
        for k in ("shards", "seed", "cases"):
            if s[k] != first[k]:
                print(f"soak: {f}: {k} {s[k]} differs from {files[0]}'s {first[k]}", file=sys.stderr)
                return 2
    seen = sorted(s["shard"] for s in shards)
    if seen != list(range(1, first["shards"] + 1)):
        print(f"soak: shards present {seen}, expected 1..{first['shards']} once each", file=sys.stderr)
        return 2
    print(report(shards))
    print(json.dumps({"totals": totals(shards), "failed_shards": [s["shard"] for s in shards if s["failed"]]}, indent=1))
    return 1 if any(s["failed"] for s in shards) else 0


if __name__ == "__main__":
    if "--shard-summary" in sys.argv:
        sys.exit(shard_summary(sys.argv[1:]))
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(merge(sys.argv[1:]))
