"""On-line inverse kinematics learning (paper section 3.2, Figure 3), humanoid right arm.

LWPPR learns, on line, resolved motion rate control for the 7-DoF right arm (hand site
``r_grip``), which then tracks a 0.2 m x 0.3 m figure-8 in front of the body:
(a) after 10 min of pseudo-random sinusoidal arm movement, (b) after one more minute of
on-line learning on the figure-8, (c) from scratch, learning while doing the figure-8
(a test every 15 s). The learner uses the preferred-posture criterion (the start
posture). Prints the figures and writes a rerun recording with the desired figure-8 and
the traces of the three cases under ``/world/figure8/<case>``, the moving hand under
``/world/hand/<case>``, the humanoid drawing the 8 after (b) under ``/world/arm``, and the
tracking error over time under ``/errors/<case>`` (timeline ``time``, s), with the RMS
of the tests of (c) (every 15 s) under
``/errors/from_scratch_test_rms``. Open it with ``rerun ik_figure3.rrd``.

    python demos/inverse_kinematics.py [--out ik_figure3.rrd] [--quick] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import rerun as rr

from dmp_lwppr.experiments.ik_arm import ArmKinematics, humanoid_right_arm
from dmp_lwppr.experiments.ik_experiments import Figure3Result, figure3_experiment
from dmp_lwppr.experiments.ik_tracking import TrackingRun
from dmp_lwppr.experiments.tasks import Figure8Task
from dmp_lwppr.recording._files import write_bytes_atomic

TIMELINE = "time"
COLORS = {
    "desired": (200, 200, 200),
    "after_random": (230, 120, 40),
    "after_figure8": (40, 170, 80),
    "from_scratch": (70, 110, 230),
}


def _trace(rec: rr.RecordingStream, case: str, run: TrackingRun, color) -> None:
    rec.log(f"world/figure8/{case}", rr.LineStrips3D([run.x], colors=[color], radii=0.002),
            static=True)  # fmt: skip
    idx = [rr.TimeColumn(TIMELINE, duration=run.t)]
    rec.send_columns(f"world/hand/{case}", indexes=idx,
                     columns=rr.Points3D.columns(positions=run.x))  # fmt: skip
    rec.send_columns(f"errors/{case}", indexes=idx,
                     columns=rr.Scalars.columns(scalars=run.error))  # fmt: skip


def _arm_scene(kin: ArmKinematics, run: TrackingRun, label: str, step: int = 4):
    """The humanoid moving its arm along ``run`` (every ``step``-th sample)."""
    from dmp_lwppr.viz.scene import SceneReplay

    qpos = np.tile(kin.model.qpos0, (run.t[::step].size, 1))
    qpos[:, kin.qpos_indices] = run.theta[::step]
    return SceneReplay(kin.model, run.t[::step], qpos, label=label,
                       site_paths={"hand": kin.end_effector})  # fmt: skip


def _log_figure3(rec: rr.RecordingStream, result: Figure3Result, path8: Figure8Task,
                 summary_text: str, kin: ArmKinematics | None) -> None:  # fmt: skip
    """Log the desired figure-8, the traces and the errors of the three cases."""
    if kin is not None:
        from dmp_lwppr.viz.scene import log_scene

        log_scene(rec, _arm_scene(kin, result.after_figure8, "arm"), timeline=TIMELINE)
    x_des = path8.evaluate(np.linspace(0.0, path8.period, 400))[0]
    rec.log("world/figure8/desired",
            rr.LineStrips3D([x_des], colors=[COLORS["desired"]], radii=0.003),
            static=True)  # fmt: skip
    _trace(rec, "after_random", result.after_random, COLORS["after_random"])
    _trace(rec, "after_figure8", result.after_figure8, COLORS["after_figure8"])
    _trace(rec, "from_scratch", result.from_scratch, COLORS["from_scratch"])
    for t, run in zip(result.scratch_test_times, result.scratch_tests, strict=True):
        if abs(t / 60.0 - round(t / 60.0)) < 1e-6:
            _trace(rec, f"from_scratch_test_minute_{round(t / 60.0)}", run, COLORS["from_scratch"])
    rec.send_columns("errors/from_scratch_test_rms",
                     indexes=[rr.TimeColumn(TIMELINE, duration=result.scratch_test_times)],
                     columns=rr.Scalars.columns(
                         scalars=[r.rms() for r in result.scratch_tests]))  # fmt: skip
    rec.send_columns("errors/figure8_learning",
                     indexes=[rr.TimeColumn(TIMELINE, duration=result.figure8_learning.t)],
                     columns=rr.Scalars.columns(scalars=result.figure8_learning.error))  # fmt: skip
    rec.log("summary", rr.TextDocument(summary_text), static=True)


def write_ik_recording(path: str | Path, result: Figure3Result, path8: Figure8Task,
                       summary_text: str, kin: ArmKinematics | None = None) -> Path:  # fmt: skip
    """Write the Figure 3 recording (desired figure-8, traces, errors) to ``path``.

    With ``kin``, also the humanoid drawing the 8 of the test after (b) under
    ``/world/arm``.
    """
    rec = rr.RecordingStream("dmp_lwppr_inverse_kinematics")
    # logged into memory, then written through a temporary file and a rename
    mem = rec.memory_recording()
    try:
        _log_figure3(rec, result, path8, summary_text, kin)
        rec.flush()
        data = mem.drain_as_bytes()
    finally:
        rec.disconnect()
    write_bytes_atomic(path, data)
    return Path(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="ik_figure3.rrd", help="rerun recording to write")
    ap.add_argument("--quick", action="store_true", help="shorter phases")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    scale = 0.2 if args.quick else 1.0

    t0 = time.perf_counter()
    kin, theta0, path8 = humanoid_right_arm()
    res = figure3_experiment(
        kin, path8, theta0=theta0, random_minutes=10.0 * scale, extra_seconds=60.0 * scale,
        scratch_minutes=1.0 if args.quick else 3.0, learner_params={"posture": theta0},
        test_every=15.0,
        seed=args.seed,
    )  # fmt: skip
    s = res.summary()
    lines = [
        f"figure-8 {path8.width:.2f} m x {path8.height:.2f} m, period {path8.period:.1f} s, "
        f"hand site {kin.end_effector}",
        f"(a) after {res.settings['random_minutes']:.0f} min random training: "
        f"RMS {1000 * s['rms_after_random_m']:.2f} mm",
        f"(b) + {res.settings['extra_seconds']:.0f} s on the figure-8: "
        f"RMS {1000 * s['rms_after_figure8_m']:.2f} mm",
    ]
    for i, (v, w) in enumerate(zip(s["rms_from_scratch_by_minute_m"],
                                   s["rms_from_scratch_during_learning_by_minute_m"],
                                   strict=True)):  # fmt: skip
        lines.append(f"(c) from scratch, minute {i + 1}: test RMS {1000 * v:.2f} mm "
                     f"(while learning and exploring {1000 * w:.2f} mm)")  # fmt: skip
    lines.append(f"receptive fields of the inverse model: {s['rfs']} after (b), "
                 f"{s['rfs_from_scratch']} from scratch")  # fmt: skip
    text = "\n".join(lines)
    print(text)
    out = write_ik_recording(args.out, res, path8, text, kin=kin)
    print(f"wrote {out} in {time.perf_counter() - t0:.1f} s (open with: rerun {out})")


if __name__ == "__main__":
    main()
