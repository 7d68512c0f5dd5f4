#!/usr/bin/env python3
"""Expected LDR-FLIP values for raycheck's FLIP cross-check (tests/metrics.rs).

Runs NVIDIA's reference FLIP (the pinned `flip-evaluator` package) on the committed image
pairs in tests/data/metrics/ and writes tests/data/metrics/flip_expected.json with, per pair,
the mean FLIP error (from `flip_evaluator.evaluate`, and the float64 mean of its error map) and the pooled values the FLIP tool
reports (weighted median, weighted 1st/3rd quartiles, min, max, from its CSV output).

Usage: reference/flip/run.sh   (sets up the venv, then runs this script)
"""

import csv
import importlib.metadata
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import flip_evaluator
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "metrics"
OUT = DATA / "flip_expected.json"

# The observer raycheck uses by default (FLIP paper: 67 pixels per degree). Passed explicitly:
# flip-evaluator's own default is computed from viewing conditions (67.0206…).
PPD = 67.0

REFERENCE = "flip_reference.png"
TESTS = ["flip_noisy.png", "flip_shifted.png", "flip_blurred.png", "flip_darker.png"]


def pooled_values(reference: Path, test: Path) -> dict:
    """The FLIP tool's pooled values for one pair, read from its CSV output."""
    with tempfile.TemporaryDirectory() as tmp:
        csv_path = Path(tmp) / "pooled.csv"
        # The tool exits the process when done, so it runs in a child; -nerm: no error map.
        subprocess.run(
            [
                sys.executable, "-c",
                "import sys, flip_evaluator.flip_python_api as f; sys.argv[0] = 'flip'; f.main()",
                "-r", str(reference), "-t", str(test), "-ppd", str(PPD),
                "-nerm", "-v", "0", "-c", str(csv_path),
            ],
            check=True,
            cwd=tmp,
        )
        with open(csv_path, newline="") as f:
            rows = list(csv.reader(f))
    header, values = rows[0], rows[1]
    return dict(zip(header, values))


def main() -> int:
    version = importlib.metadata.version("flip-evaluator")
    pairs = []
    for name in TESTS:
        ref, test = DATA / REFERENCE, DATA / name
        error_map, mean, params = flip_evaluator.evaluate(
            str(ref), str(test), "LDR", applyMagma=False, parameters={"ppd": PPD}
        )
        error_map = np.asarray(error_map, dtype=np.float64)
        pooled = pooled_values(ref, test)
        entry = {
            "reference": REFERENCE,
            "test": name,
            "mean": float(mean),
            "mean_of_map_f64": float(error_map.mean()),
            "weighted_median": float(pooled["Weighted median"]),
            "weighted_q1": float(pooled["1st weighted quartile"]),
            "weighted_q3": float(pooled["3rd weighted quartile"]),
            "min": float(pooled["Min"]),
            "max": float(pooled["Max"]),
        }
        pairs.append(entry)
        print(f"{name}: mean {entry['mean']:.7f} (ppd {params['ppd']})")
    doc = {
        "tool": f"flip-evaluator {version}",
        "mode": "LDR",
        "ppd": PPD,
        "generator": "reference/flip/flip_expected.py",
        "notes": "mean: flip_evaluator.evaluate's mean (accumulated by the tool in float); "
        "mean_of_map_f64: the mean of its float32 error map accumulated in float64; "
        "the other values: the FLIP tool's pooled values (CSV, 6 decimals)",
        "pairs": pairs,
    }
    OUT.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
