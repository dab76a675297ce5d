"""Screen candidate LWPPR parameters on the rows of ``benchmarks/lwppr.py`` (issue 12).

Unlike ``lwppr.py --defaults``, the candidate is added to *every* row, LWPR's settings
included (those rows take our defaults for what they do not set). Same data, order and
nMSE as :func:`lwppr.run_streaming`; no timings. Prints, per candidate, each row's nMSE
mean over the seeds and its mean RF count (``--per-seed``: the seeds' nMSE too).

Run as ``OMP_NUM_THREADS=1 python benchmarks/lwppr_screen.py '[{}, {"alloc_ratio": 0}]'
--seeds 5 [--first-seed 5] [--rows "2d init_D 5,20d lwpr"] [--per-seed]``. The
candidates of ``docs/decisions.md`` LWPPR 5z-5zc were measured with it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
from lwppr import LWPR_SETTINGS_2D, LWPR_SETTINGS_20D, run_streaming  # noqa: E402

#: name -> (irrelevant inputs, epochs, settings), the benchmark's rows.
ROWS: dict[str, tuple[int, int, dict]] = {
    "2d init_D 5": (0, 20, {"init_D": 5.0}),
    "2d defaults": (0, 20, {}),
    "2d init_D 100": (0, 20, {"init_D": 100.0}),
    "2d init_D 500": (0, 20, {"init_D": 500.0}),
    "2d lwpr": (0, 20, dict(LWPR_SETTINGS_2D)),
    "20d lwpr": (18, 25, dict(LWPR_SETTINGS_20D)),
    "20d defaults": (18, 25, {}),
}


def screen(cand: dict, rows: list[str], seeds: range) -> list[tuple[str, list[float], float]]:
    """``(row, nMSE per seed, mean RF count)`` of each row with ``cand`` added."""
    out = []
    for name in rows:
        n_irr, epochs, settings = ROWS[name]
        runs = [run_streaming(s, n_irr, epochs, {**settings, **cand}, repeats=1) for s in seeds]
        out.append((name, [r["nmse"] for r in runs], float(np.mean([r["rfs"] for r in runs]))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("candidates", help="JSON list of parameter dicts")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--rows", default=",".join(ROWS))
    ap.add_argument("--per-seed", action="store_true")
    args = ap.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    for cand in json.loads(args.candidates):
        parts = []
        for name, nm, rfs in screen(cand, args.rows.split(","), seeds):
            each = (" [" + " ".join(f"{v:.3f}" for v in nm) + "]") if args.per_seed else ""
            parts.append(f"{name} {np.mean(nm):.4f} ({rfs:.0f}){each}")
        print(json.dumps(cand), " | ".join(parts), flush=True)


if __name__ == "__main__":
    main()
