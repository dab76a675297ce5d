"""Benchmark of the movement primitives: reproduction on the suite, fit, rollout and step.

Run as ``OMP_NUM_THREADS=1 python benchmarks/primitive.py``. Prints a reproduction table
(RMS error / range of motion per demonstration of :mod:`dmp_lwppr.synthetic`, own goal
and duration), the timings, the same figures for ``movement_primitives`` and ``pydmps``
on the same demonstration when they are installed (they are not dependencies), and as
its last line one JSON object with ``repro_worst`` (fraction), ``fit_ms_30x1000``,
``rollout_ms_30x1000`` and ``us_step_30``.

Targets (issue 3): repro_worst <= 0.01, fit <= 50 ms, rollout <= 20 ms, step <= 30 us.

``python benchmarks/primitive.py --sweep`` instead measures the reproduction error of
candidate canonical constants and RF widths over the suite (seeds 0-2, forehand30 cut to
12 joints), the measurement behind the defaults of :mod:`dmp_lwppr.primitive`.
``--regressor JSON`` passes LWPPR parameters to every ``Primitive.fit`` (e.g.
``--regressor '{"fit_metric_passes": 10}'``).
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.interpolate import make_interp_spline  # noqa: E402

from dmp_lwppr import synthetic  # noqa: E402
from dmp_lwppr.primitive import Primitive  # noqa: E402


def repro_error(y: np.ndarray, t_out: np.ndarray, t: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Per-joint RMS(y - Y) / range(Y), ``y`` sampled at ``t_out`` (from 0), ``Y`` at ``t``."""
    yi = make_interp_spline(t_out, y, k=3)(np.clip(t - t[0], t_out[0], t_out[-1]))
    return np.sqrt(np.mean((yi - Y) ** 2, axis=0)) / np.ptp(Y, axis=0)


def best_of(fn, repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls, in seconds."""
    return best_of_both(fn, repeat)[0]


def best_of_both(fn, repeat: int) -> tuple[float, float]:
    """Smallest wall time and smallest process CPU time of ``repeat`` calls, in seconds.

    On a loaded machine the CPU time is the better estimate of the unloaded wall time.
    """
    wall, cpu = np.inf, np.inf
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


#: LWPPR parameters given with ``--regressor JSON`` (None: the primitive's defaults).
REGRESSOR = (
    json.loads(sys.argv[sys.argv.index("--regressor") + 1]) if "--regressor" in sys.argv else None
)


def reproduction_table(seed: int) -> float:
    print(f"Reproduction on the synthetic suite (seed {seed}), RMS error / range of motion")
    print(
        f"{'demo':14s} {'joints':>6s} {'samples':>7s} {'worst':>8s} {'mean':>8s} {'RFs/joint':>9s}"
    )
    worst = 0.0
    for name, (t, Y, names) in synthetic.suite(seed=seed).items():
        prim = Primitive.fit(t, Y, names, regressor=REGRESSOR)
        tr = prim.rollout(dt=prim.tau / 4000)
        err = repro_error(tr.y, tr.t, t, Y)
        worst = max(worst, float(err.max()))
        print(f"{name:14s} {Y.shape[1]:6d} {Y.shape[0]:7d} {err.max() * 100:7.3f}% "
              f"{err.mean() * 100:7.3f}% {int(prim.forcing_table.nrf.max()):9d}")  # fmt: skip
    return worst


def others(t: np.ndarray, Y: np.ndarray) -> None:
    """Reproduction and timings of movement_primitives and pydmps on the same demo."""
    tau = t[-1] - t[0]
    dt = tau / (t.shape[0] - 1)
    try:
        from movement_primitives.dmp import DMP
    except ImportError as exc:  # pragma: no cover - optional
        print(f"movement_primitives: not installed ({exc})")
    else:
        for n_w in (10, 50):
            dmp = DMP(n_dims=Y.shape[1], execution_time=tau, dt=dt, n_weights_per_dim=n_w)
            fit_s = best_of(lambda d=dmp: d.imitate(t - t[0], Y), 3)
            dmp.configure(start_y=Y[0], goal_y=Y[-1])
            roll_s = best_of(lambda d=dmp: d.open_loop(), 3)
            T, y = dmp.open_loop()
            err = repro_error(y, T, t, Y)
            print(f"movement_primitives DMP ({n_w} weights/dim): worst {err.max() * 100:.3f}% "
                  f"mean {err.mean() * 100:.3f}%, fit {fit_s * 1e3:.1f} ms, "
                  f"rollout {roll_s * 1e3:.1f} ms")  # fmt: skip
    try:
        import pydmps.dmp_discrete
    except ImportError as exc:  # pragma: no cover - optional
        print(f"pydmps: not installed ({exc})")
    else:
        for n_bfs in (50, 200):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                d = pydmps.dmp_discrete.DMPs_discrete(
                    n_dmps=Y.shape[1], n_bfs=n_bfs, dt=1.0 / (t.shape[0] - 1)
                )
                t0 = time.perf_counter()
                d.imitate_path(y_des=Y.T.copy())
                fit_s = time.perf_counter() - t0
                t0 = time.perf_counter()
                y, _, _ = d.rollout(timesteps=t.shape[0])
                roll_s = time.perf_counter() - t0
            err = repro_error(y, np.linspace(0, tau, y.shape[0]), t, Y)
            print(f"pydmps DMPs_discrete ({n_bfs} basis functions): worst {err.max() * 100:.3f}% "
                  f"mean {err.mean() * 100:.3f}%, fit {fit_s * 1e3:.1f} ms, "
                  f"rollout {roll_s * 1e3:.1f} ms")  # fmt: skip


#: Candidates of the sweep: (a_s, a_r, b, b_v) and (init_D, w_gen).
SWEEP_CANONICAL = [(5, 4, 20, 3), (20, 2, 5, 3), (50, 2.5, 12, 3), (20, 2.5, 8, 3), (20, 3, 10, 3),
                   (20, 2.5, 8, 2), (20, 2.5, 8, 4), (10, 1, 2, 3)]  # fmt: skip
SWEEP_RF = [(10000.0, 0.2), (20000.0, 0.2), (20000.0, 0.5)]


def sweep() -> int:
    """Worst RMS/range over the suite for each candidate (seeds 0, 1, 2)."""
    import itertools

    from dmp_lwppr.canonical import CanonicalSystem

    print("a_s  a_r  b    b_v  init_D  w_gen  s(tau)/s0  1-x(tau)  RFs  worst seed 0/1/2")
    suites = []
    for seed in (0, 1, 2):
        demos = synthetic.suite(seed=seed)
        t, Y, names = demos["forehand30"]
        demos["forehand30"] = (t, Y[:, :12], names[:12])
        suites.append(demos)
    for (a_s, a_r, b, b_v), (init_d, w_gen) in itertools.product(SWEEP_CANONICAL, SWEEP_RF):
        cs = CanonicalSystem(a_s=a_s, a_r=a_r, b=b, b_v=b_v)
        o = cs.integrate(np.linspace(0, 1, 201), y0=np.zeros(1), gc=np.ones(1), tau=1.0)
        worst, nrf = [], 0
        for demos in suites:
            w = 0.0
            for t, Y, names in demos.values():
                prim = Primitive.fit(t, Y, names, a_s=a_s, a_r=a_r, b=b, b_v=b_v,
                                     regressor={"init_D": init_d, "w_gen": w_gen})  # fmt: skip
                tr = prim.rollout(dt=prim.tau / 2000)
                w = max(w, float(repro_error(tr.y, tr.t, t, Y).max()))
                nrf = max(nrf, int(prim.forcing_table.nrf.max()))
            worst.append(w)
        print(f"{a_s:<4g} {a_r:<4g} {b:<4g} {b_v:<4g} {init_d:<7g} {w_gen:<6g} "
              f"{o['s'][-1, 0] / o['s'][0, 0]:<10.3f} {1 - o['x'][-1, 0]:<9.3f} {nrf:<4d} "
              + "/".join(f"{w * 100:.2f}%" for w in worst), flush=True)  # fmt: skip
    return 0


def main() -> int:
    if "--sweep" in sys.argv[1:]:
        return sweep()
    worst = reproduction_table(seed=0)
    print()
    t, Y, names = synthetic.make_demo("forehand30", seed=0)
    assert Y.shape == (1001, 30)
    Primitive.fit(t, Y, names)  # compile and warm up
    fit_s, fit_cpu = best_of_both(lambda: Primitive.fit(t, Y, names), 5)
    prim = Primitive.fit(t, Y, names)
    dt = prim.tau / 1000
    prim.rollout(dt=dt)
    roll_s, roll_cpu = best_of_both(lambda: prim.rollout(dt=dt), 20)
    state = prim.start()
    state.step(dt)
    n = 1000
    step_us, step_cpu = np.inf, np.inf
    for _ in range(5):
        state = prim.start()
        c0, t0 = time.process_time(), time.perf_counter()
        for _ in range(n):
            state.step(dt)
        step_us = min(step_us, (time.perf_counter() - t0) / n * 1e6)
        step_cpu = min(step_cpu, (time.process_time() - c0) / n * 1e6)
    targets_s, _ = best_of_both(lambda: prim.learning_targets(t, Y), 5)
    nrf = prim.forcing_table.nrf
    print(f"forehand30 (30 joints x 1001 samples, {int(nrf.min())}-{int(nrf.max())} RFs/joint), "
          "best wall time (best CPU time):")  # fmt: skip
    print(f"  fit           {fit_s * 1e3:8.1f} ms ({fit_cpu * 1e3:.1f})  target <= 50; of which "
          f"smoothing + learning targets {targets_s * 1e3:.1f} ms, the rest 30 LWPPR.fit")  # fmt: skip
    print(f"  rollout 1000  {roll_s * 1e3:8.1f} ms ({roll_cpu * 1e3:.1f})  target <= 20")
    print(f"  step          {step_us:8.1f} us ({step_cpu:.1f})  target <= 30")
    tr = prim.rollout()
    err = repro_error(tr.y, tr.t, t, Y)
    print(f"  dmp_lwppr reproduction: worst {err.max() * 100:.3f}% mean {err.mean() * 100:.3f}%")
    print()
    print("Other libraries on the same demonstration (forehand30):")
    others(t, Y)
    print(json.dumps({
        "repro_worst": round(worst, 6),
        "fit_ms_30x1000": round(fit_s * 1e3, 2),
        "rollout_ms_30x1000": round(roll_s * 1e3, 2),
        "us_step_30": round(step_us, 2),
    }))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
