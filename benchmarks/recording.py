"""Timings of the recording layer and the command line's start-up.

Run: ``OMP_NUM_THREADS=1 python benchmarks/recording.py``. Prints one line per figure and,
last, one JSON object with all of them (seconds).

- ``cli_help_s``: ``dmp-lwppr --help`` in a fresh interpreter (what a user waits for;
  the subcommands import numpy / h5py / mujoco / rerun only when they run);
- ``import_cli_s``: ``import dmp_lwppr.cli`` alone, in a fresh interpreter;
- ``csv_import_s``: ``from_csv`` of a 10 s recording at 1 kHz of 30 joints (10 001 rows);
- ``save_s`` / ``load_s``: that demonstration written to / read from HDF5;
- ``resample_s``: its cubic-spline resampling to 250 Hz.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dmp_lwppr.recording.demonstration import Demonstration, from_csv


def _best(fn, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _fresh(code: str) -> float:
    def run() -> None:
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)

    return _best(run, repeat=3)


def main() -> dict[str, float]:
    results: dict[str, float] = {}
    results["cli_help_s"] = _fresh("import dmp_lwppr.cli as c; c.main(['--help'])")
    results["import_cli_s"] = _fresh("import dmp_lwppr.cli")
    with tempfile.TemporaryDirectory() as tmp:
        t = np.arange(10_001) / 1000.0
        y = np.sin(np.outer(t, np.linspace(0.5, 3.0, 30)))
        csv = Path(tmp) / "rec.csv"
        header = ",".join(["t", *(f"q{j}" for j in range(30))])
        np.savetxt(csv, np.column_stack([t, y]), delimiter=",", header=header, comments="")
        demo = from_csv(csv)
        results["csv_import_s"] = _best(lambda: from_csv(csv), repeat=3)
        h5 = Path(tmp) / "rec.h5"
        results["save_s"] = _best(lambda: demo.save(h5))
        results["load_s"] = _best(lambda: Demonstration.load(h5))
        results["resample_s"] = _best(lambda: demo.resample(250.0))
    for key, value in results.items():
        print(f"{key:>14}: {value * 1e3:9.2f} ms")
    print(json.dumps({k: round(v, 6) for k, v in results.items()}))
    return results


if __name__ == "__main__":
    main()
