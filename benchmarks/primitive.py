"""Benchmark of the movement primitives: reproduction on two suites, fit, rollout and step.

Run as ``OMP_NUM_THREADS=1 python benchmarks/primitive.py``. Prints

- a reproduction table (RMS error / range of motion per demonstration of
  :mod:`dmp_lwppr.experiments.synthetic`, own goal and duration, against the noisy samples);
- the sub-movement suite (issue 16: :func:`dmp_lwppr.experiments.synthetic.submovement_suite`, 7
  joints that stop at 1-3 via points, one 0.12-0.2 s segment at 15-25 rad/s per joint,
  120/250/500/1000 Hz, 1 mrad noise), judged against the noise-free movement: worst
  joint's RMS / range and the start error ``|y(0) - clean(0)| / range``, seeds 0-4 (mean
  and spread), beside the same figures with the previous defaults;
- the smooth 7-joint demonstration (:func:`dmp_lwppr.experiments.synthetic.smooth_demo`, minimum
  jerk plus bumps, 1000 samples over 1 s) RMSE in mrad, beside ``movement_primitives``
  (50 weights per joint) when installed;
- the timings, and the same figures for ``movement_primitives`` and ``pydmps`` on the
  forehand30 demonstration when they are installed (they are not dependencies);

and as its last line one JSON object with ``repro_worst`` (fraction, present suite, seed
0), ``submovement_repro_worst`` and ``start_err`` (fractions, sub-movement suite, seed
0; ``_mean`` / ``_std`` over seeds 0-4), ``smooth7_rmse_mrad`` and
``smooth7_rmse_mrad_movement_primitives``, ``fit_ms_30x1000``, ``rollout_ms_30x1000``
and ``us_step_30``.

Targets: repro_worst and submovement_repro_worst <= 0.01, start_err <= 0.001, smooth7
below movement_primitives', fit <= 50 ms, rollout <= 20 ms, step <= 30 us (issues 3, 16).

``python benchmarks/primitive.py --sweep`` instead measures the reproduction error of
candidate canonical constants and RF widths over the suite (seeds 0-2, forehand30 cut to
12 joints), the measurement behind the canonical defaults of :mod:`dmp_lwppr.primitive.constants`;
``--sweep-rf`` that of the smoothing bandwidth, RF width and density floor over both
suites (seeds 0-2), the measurement behind the forcing-term defaults; ``--timings`` only
the timings (to repeat them when the machine is quiet).
``--regressor JSON`` passes LWPPR parameters to every ``Primitive.fit`` (e.g.
``--regressor '{"fit_metric_passes": 10}'``), ``--primitive JSON`` primitive constants
(e.g. ``--primitive '{"rf_width": "fixed"}'``, the hand-set RF width of before issue 12
instead of the default, the width by the forcing term's block leave-out error,
:mod:`dmp_lwppr.primitive.width`), ``--loo-block X`` that block's half-width in
smoothing bandwidths (``width.LOO_BLOCK``). With the default ``rf_width`` the
``init_D`` in ``--regressor`` is the centre of the width search.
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

from dmp_lwppr.experiments import synthetic  # noqa: E402
from dmp_lwppr.primitive import width  # noqa: E402
from dmp_lwppr.primitive.dmp import Primitive  # noqa: E402


def repro_error(y: np.ndarray, t_out: np.ndarray, t: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Per-joint RMS(y - Y) / range(Y), ``y`` sampled at ``t_out`` (from 0), ``Y`` at ``t``."""
    yi = make_interp_spline(t_out, y, k=3)(np.clip(t - t[0], t_out[0], t_out[-1]))
    return np.sqrt(np.mean((yi - Y) ** 2, axis=0)) / np.ptp(Y, axis=0)


def rmse(prim: Primitive, t: np.ndarray, clean: np.ndarray) -> float:
    """RMS over all joints and samples of a fine rollout against ``clean`` (N, J), rad."""
    tr = prim.rollout(dt=prim.tau / 4000)
    yi = make_interp_spline(tr.t, tr.y, k=3)(np.clip(t - t[0], 0, tr.t[-1]))
    return float(np.sqrt(np.mean((yi - clean) ** 2)))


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

#: Primitive constants given with ``--primitive JSON`` (applied to every fit but the
#: previous defaults').
PRIMITIVE = (
    json.loads(sys.argv[sys.argv.index("--primitive") + 1]) if "--primitive" in sys.argv else {}
)
if "--loo-block" in sys.argv:
    width.LOO_BLOCK = float(sys.argv[sys.argv.index("--loo-block") + 1])
FIT = {**PRIMITIVE, **({} if REGRESSOR is None else {"regressor": REGRESSOR})}


def reproduction_table(seed: int) -> float:
    print(f"Reproduction on the synthetic suite (seed {seed}), RMS error / range of motion")
    print(
        f"{'demo':14s} {'joints':>6s} {'samples':>7s} {'worst':>8s} {'mean':>8s} {'RFs/joint':>9s}"
    )
    worst = 0.0
    for name, (t, Y, names) in synthetic.suite(seed=seed).items():
        prim = Primitive.fit(t, Y, names, **FIT)
        tr = prim.rollout(dt=prim.tau / 4000)
        err = repro_error(tr.y, tr.t, t, Y)
        worst = max(worst, float(err.max()))
        print(f"{name:14s} {Y.shape[1]:6d} {Y.shape[0]:7d} {err.max() * 100:7.3f}% "
              f"{err.mean() * 100:7.3f}% {int(prim.forcing_table.nrf.max()):9d}")  # fmt: skip
    return worst


#: The defaults before issue 16, emulated: natural spline ends, bandwidth 1 %, RFs on s of
#: one width, LWPPR's init_S2. (The smoother itself is now the quintic; the cubic of
#: before measured a little worse: docs/decisions.md, decision 18.)
PREVIOUS_DEFAULTS = {"bandwidth": 0.01, "ends": "free", "phase_input": "s", "rf_density": None,
                     "rf_width": "fixed",
                     "regressor": {"init_D": 20000.0, "init_S2": 1e-3}}  # fmt: skip


def submovement_figures(seed: int, **params) -> tuple[float, float, dict[str, tuple]]:
    """Worst RMS/range and worst start error/range over the sub-movement suite (vs clean)."""
    worst, start, rows = 0.0, 0.0, {}
    for name, (t, Y, clean, names) in synthetic.submovement_suite(seed=seed).items():
        prim = Primitive.fit(t, Y, names, **params)
        tr = prim.rollout(dt=prim.tau / 4000)
        err = repro_error(tr.y, tr.t, t, clean)
        st = np.abs(tr.y[0] - clean[0]) / np.ptp(clean, axis=0)
        worst, start = max(worst, float(err.max())), max(start, float(st.max()))
        rows[name] = (Y.shape, float(err.max()), float(err.mean()), float(st.max()),
                      int(prim.forcing_table.nrf.max()))  # fmt: skip
    return worst, start, rows


def submovement_table(seeds: tuple[int, ...] = (0, 1, 2, 3, 4)) -> dict[str, float]:
    print("Sub-movement suite (issue 16), against the noise-free movement, RMS / range and "
          "start error |y(0) - clean(0)| / range")  # fmt: skip
    print(f"{'demo':8s} {'samples':>7s} {'worst':>8s} {'mean':>8s} {'start':>8s} {'RFs':>5s}")
    out: dict[str, list[float]] = {"worst": [], "start": [], "prev_worst": [], "prev_start": []}
    for seed in seeds:
        w, st, rows = submovement_figures(seed, **FIT)
        if seed == seeds[0]:
            for name, (shape, ew, em, es, nrf) in rows.items():
                print(f"{name:8s} {shape[0]:7d} {ew * 100:7.3f}% {em * 100:7.3f}% "
                      f"{es * 100:7.3f}% {nrf:5d}")  # fmt: skip
        pw, pst, _ = submovement_figures(seed, **PREVIOUS_DEFAULTS)
        for key, val in zip(out, (w, st, pw, pst), strict=True):
            out[key].append(val)
    for label, wk, sk in (("defaults", "worst", "start"),
                          ("previous defaults", "prev_worst", "prev_start")):  # fmt: skip
        w, st = np.array(out[wk]), np.array(out[sk])
        print(f"  {label:18s} seeds {seeds[0]}-{seeds[-1]}: worst "
              + "/".join(f"{x * 100:.2f}" for x in w)
              + f" % (mean {w.mean() * 100:.2f} +- {w.std() * 100:.2f}), start "
              + "/".join(f"{x * 100:.3f}" for x in st)
              + f" % (mean {st.mean() * 100:.3f} +- {st.std() * 100:.3f})")  # fmt: skip
    return {
        "submovement_repro_worst": out["worst"][0], "start_err": out["start"][0],
        "submovement_repro_worst_mean": float(np.mean(out["worst"])),
        "submovement_repro_worst_std": float(np.std(out["worst"])),
        "start_err_mean": float(np.mean(out["start"])), "start_err_std": float(np.std(out["start"])),
    }  # fmt: skip


def _mp_rmse(t: np.ndarray, Y: np.ndarray, clean: np.ndarray, n_w: int = 50) -> float | None:
    """movement_primitives' DMP reproduction RMSE (rad) on a demonstration, or None."""
    try:
        from movement_primitives.dmp import DMP
    except ImportError:  # pragma: no cover - optional
        return None
    tau = t[-1] - t[0]
    dmp = DMP(n_dims=Y.shape[1], execution_time=tau, dt=tau / (t.shape[0] - 1),
              n_weights_per_dim=n_w)  # fmt: skip
    dmp.imitate(t - t[0], Y)
    dmp.configure(start_y=Y[0], goal_y=Y[-1])
    T, y = dmp.open_loop()
    yi = make_interp_spline(T, y, k=3)(np.clip(t - t[0], T[0], T[-1]))
    return float(np.sqrt(np.mean((yi - clean) ** 2)))


def smooth_table(seeds: tuple[int, ...] = (0, 1, 2, 3, 4)) -> dict[str, float]:
    print("Smooth 7-joint demonstration (minimum jerk plus bumps, 1000 samples over 1 s), "
          "reproduction RMSE (mrad)")  # fmt: skip
    ours, prev, mp = [], [], []
    for seed in seeds:
        t, Y, clean, names = synthetic.smooth_demo(seed=seed)
        for params, acc in ((FIT, ours), (PREVIOUS_DEFAULTS, prev)):
            acc.append(rmse(Primitive.fit(t, Y, names, **params), t, clean) * 1e3)
        r = _mp_rmse(t, Y, clean)
        mp.append(np.nan if r is None else r * 1e3)
    for label, vals in (("dmp_lwppr", ours), ("dmp_lwppr previous defaults", prev),
                        ("movement_primitives (50 weights/dim)", mp)):  # fmt: skip
        v = np.array(vals)
        print(f"  {label:38s} " + "/".join(f"{x:.2f}" for x in v)
              + f" (mean {np.mean(v):.2f} +- {np.std(v):.2f})")  # fmt: skip
    return {"smooth7_rmse_mrad": ours[0], "smooth7_rmse_mrad_movement_primitives": mp[0]}


def sweep_rf() -> int:
    """Bandwidth x RF width x density floor over both suites (seeds 0-2)."""
    print("bandwidth init_D floor  RFs  sub-movement worst 0/1/2  start 0/1/2  smooth7 mrad  "
          "suite worst 0/1/2")  # fmt: skip
    grid = [(0.003, d, fl) for fl in (0.1, 0.25, 0.5, None) for d in (10000, 20000, 40000)]
    grid += [(bw, 20000, 0.25) for bw in (0.002, 0.004, 0.006, 0.01)]
    for bw, d, fl in grid:
        kw = {"bandwidth": bw, "rf_density": fl, "regressor": {"init_D": float(d)}}
        sub, st, sm7, old, nrf = [], [], [], [], 0
        for seed in (0, 1, 2):
            w, s0, rows = submovement_figures(seed, **kw)
            sub.append(w)
            st.append(s0)
            nrf = max(nrf, max(r[4] for r in rows.values()))
            t, Y, clean, names = synthetic.smooth_demo(seed=seed)
            sm7.append(rmse(Primitive.fit(t, Y, names, **kw), t, clean) * 1e3)
            ow = 0.0
            for t, Y, names in synthetic.suite(seed=seed).values():
                prim = Primitive.fit(t, Y, names, **kw)
                tr = prim.rollout(dt=prim.tau / 2000)
                ow = max(ow, float(repro_error(tr.y, tr.t, t, Y).max()))
            old.append(ow)
        print(f"{bw:<9g} {d:<6d} {str(fl):5s} {nrf:4d}  "
              + "/".join(f"{x * 100:.2f}%" for x in sub) + "  "
              + "/".join(f"{x * 100:.3f}%" for x in st) + "  "
              + "/".join(f"{x:.2f}" for x in sm7) + "  "
              + "/".join(f"{x * 100:.2f}%" for x in old), flush=True)  # fmt: skip
    return 0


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

    from dmp_lwppr.primitive.canonical import CanonicalSystem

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
    if "--sweep-rf" in sys.argv[1:]:
        return sweep_rf()
    timings_only = "--timings" in sys.argv[1:]
    if timings_only:
        worst, sub, smooth7 = None, {}, {}
    else:
        worst = reproduction_table(seed=0)
        print()
        sub = submovement_table()
        print()
        smooth7 = smooth_table()
        print()
    t, Y, names = synthetic.make_demo("forehand30", seed=0)
    assert Y.shape == (1001, 30)
    Primitive.fit(t, Y, names, **FIT)  # compile and warm up
    fit_s, fit_cpu = best_of_both(lambda: Primitive.fit(t, Y, names, **FIT), 5)
    prim = Primitive.fit(t, Y, names, **FIT)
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
    if not timings_only:
        print()
        print("Other libraries on the same demonstration (forehand30):")
        others(t, Y)
    print(json.dumps({
        **({} if worst is None else {"repro_worst": round(worst, 6)}),
        **{k: round(v, 6) for k, v in sub.items()},
        **{k: round(v, 4) for k, v in smooth7.items()},
        "fit_ms_30x1000": round(fit_s * 1e3, 2),
        "fit_cpu_ms_30x1000": round(fit_cpu * 1e3, 2),
        "rollout_ms_30x1000": round(roll_s * 1e3, 2),
        "us_step_30": round(step_us, 2),
    }))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
