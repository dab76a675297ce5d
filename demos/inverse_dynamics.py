"""On-line inverse dynamics learning (paper section 3.1, Figure 2) on the whole humanoid.

The 32-joint humanoid is under a computed-torque controller with low PD gains; LWPPR
learns the feedforward on line (inputs q, qd, qdd of all 32 joints, outputs the torques of
all 32 joints, one update per 2 ms control step) while a pseudo-randomly drifting
version of the task is performed; every 10 s learning is frozen and the fixed test
pattern is performed. Two tasks (``--task``): ``figure8`` (default; the right hand draws
an upright 0.1 m x 0.2 m figure-8 at 2 Hz, ``HUMANOID_LEARNER``) and ``whole_body`` (a
squat with a torso twist, one per second, ``WHOLE_BODY_LEARNER``). Compared with the PD
controller alone, the exact model (``mj_inverse``), a rigid-body model whose masses and
inertias are 20 % off, and the rigid-body model identified by least squares from the
same training data.

Writes a rerun recording: the desired hand path and the hand trace of every controller as
3-D line strips under ``/world/figure8/<controller>`` (Figure 2a/b), the moving hand
under ``/world/hand/<controller>`` (timeline ``time``, s), the test RMS over learning time
(the learning curve, one point per 10 s) under ``/rms/<controller>`` (timeline
``learning_time``, s) and the tracking error during on-line learning (RMS over each
period of the task) under ``/errors/training`` (timeline ``learning_time``). Prints the
figures. Open it with ``rerun id_figure2.rrd``.

    python demos/inverse_dynamics.py [--out id_figure2.rrd | --rerun id_figure2.rrd]
                                     [--task figure8 | whole_body] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from dmp_lwppr.experiments import inverse_dynamics as idn
from dmp_lwppr.recording._files import write_bytes_atomic

TIMELINE = "time"
LEARNING = "learning_time"
COLORS = {
    "desired": (200, 200, 200),
    "pd_only": (220, 60, 60),
    "exact_model": (40, 170, 80),
    "rigid_body_wrong": (230, 150, 30),
    "identified_rigid_body": (170, 80, 200),
}
LWPPR_COLORS = [
    (180, 215, 255),
    (140, 185, 250),
    (100, 150, 240),
    (70, 120, 230),
    (40, 80, 210),
    (10, 40, 170),
]


def _trace(rec: rr.RecordingStream, label: str, run: idn.TrackingResult, color, t_from: float):
    sel = run.t >= run.t[0] + t_from
    rec.log(
        f"world/figure8/{label}",
        rr.LineStrips3D([run.x[sel]], colors=[color], radii=0.0007),
        static=True,
    )
    rec.send_columns(
        f"world/hand/{label}",
        indexes=[rr.TimeColumn(TIMELINE, duration=run.t)],
        columns=rr.Points3D.columns(positions=run.x),
    )


def _blueprint(ex: idn.Experiment) -> rrb.Blueprint:
    """The figure-8 seen from in front of the robot beside the RMS plots and the summary."""
    center = np.asarray(ex.test_task.center, dtype=float)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="figure-8 (Fig. 2a/b), seen from in front of the robot",
                origin="/world",
                eye_controls=rrb.EyeControls3D(
                    kind=rrb.Eye3DKind.Orbital,
                    position=center + np.array([0.6, 0.0, 0.05]),
                    look_target=center,
                    eye_up=(0.0, 0.0, 1.0),
                ),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name=f"test RMS ({'m' if ex.metric == 'cartesian' else 'rad'}) "
                    "over learning time",
                    origin="/rms",
                ),
                rrb.TimeSeriesView(name="RMS per task period while learning", origin="/errors"),
                rrb.TextDocumentView(name="summary", origin="/summary"),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=LEARNING),
        collapse_panels=True,
    )


def _log_rms(
    rec: rr.RecordingStream,
    ex: idn.Experiment,
    baselines: dict[str, idn.TrackingResult],
    curve: idn.LearningCurve,
    t_from: float,
) -> None:
    """The learning curve, the baselines' scores and the error while learning."""
    times = np.asarray(curve.checkpoints)
    rec.send_columns(
        "rms/lwppr",
        indexes=[rr.TimeColumn(LEARNING, duration=times)],
        columns=rr.Scalars.columns(scalars=[curve.rms[c] for c in curve.checkpoints]),
    )
    for name, run in baselines.items():
        rec.send_columns(
            f"rms/{name}",
            indexes=[rr.TimeColumn(LEARNING, duration=np.r_[0.0, times[-1]])],
            columns=rr.Scalars.columns(scalars=np.full(2, run.score(ex.metric, t_from))),
        )
    # error while learning (the experiment's metric): RMS over windows of one task period
    seg_t = np.concatenate([s.t for s in curve.training])
    a, b = ("x", "x_des") if ex.metric == "cartesian" else ("q", "q_des")
    seg_e2 = np.concatenate(
        [np.sum((getattr(s, a) - getattr(s, b)) ** 2, axis=1) for s in curve.training]
    )
    per = max(1, int(round(ex.train_task.period / ex.train.dt)))
    n_win = len(seg_t) // per
    win_rms = np.sqrt(seg_e2[: n_win * per].reshape(n_win, per).mean(axis=1))
    rec.send_columns(
        "errors/training",
        indexes=[rr.TimeColumn(LEARNING, duration=seg_t[per - 1 : n_win * per : per])],
        columns=rr.Scalars.columns(scalars=win_rms),
    )


def write_id_recording(
    path: str | Path,
    ex: idn.Experiment,
    baselines: dict[str, idn.TrackingResult],
    curve: idn.LearningCurve,
    summary: str,
    *,
    t_from: float = 0.5,
) -> Path:
    """Write the Figure 2 recording to ``path`` (see the module docstring).

    Logged into memory and written through a temporary file and a rename
    (:func:`dmp_lwppr.recording._files.write_bytes_atomic`): a failed write leaves no
    partial recording.
    """
    rec = rr.RecordingStream("dmp_lwppr_inverse_dynamics")
    mem = rec.memory_recording()
    try:
        rec.send_blueprint(_blueprint(ex))
        one_period = ex.test.t <= ex.test_task.period + 1e-9  # the desired hand path
        rec.log(
            "world/figure8/desired",
            rr.LineStrips3D([ex.test.x[one_period]], colors=[COLORS["desired"]], radii=0.0015),
            static=True,
        )
        for name, run in baselines.items():
            _trace(rec, name, run, COLORS[name], t_from)
        for i, c in enumerate(curve.checkpoints):
            _trace(rec, f"lwppr_{int(c)}s", curve.tests[c], LWPPR_COLORS[i % 6], t_from)
        _log_rms(rec, ex, baselines, curve, t_from)
        rec.log("summary", rr.TextDocument(summary), static=True)
        rec.flush()
        data = mem.drain_as_bytes()
    finally:
        rec.disconnect()
    write_bytes_atomic(path, data)
    return Path(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--out", "--rerun", dest="out", default="id_figure2.rrd", help="rerun recording to write"
    )
    ap.add_argument("--task", choices=("figure8", "whole_body"), default="figure8")
    ap.add_argument("--quick", action="store_true", help="10 s of learning instead of 60 s")
    args = ap.parse_args()
    t0 = time.perf_counter()
    train_seconds = 10.0 if args.quick else 60.0
    if args.task == "figure8":
        ex, settings = idn.humanoid_experiment(train_seconds=train_seconds), idn.HUMANOID_LEARNER
    else:
        ex = idn.whole_body_experiment(train_seconds=train_seconds)
        settings = idn.WHOLE_BODY_LEARNER
    learner = ex.make_learner(**settings)
    checkpoints = tuple(float(c) for c in np.arange(10.0, train_seconds + 1e-9, 10.0))
    curve = ex.learning_curve(learner, checkpoints)
    baselines = {
        name: idn.run_tracking(ex.model, ex.test, controller=ff, gains=ex.gains)
        for name, ff in ex.baselines(training=curve.training).items()
    }
    scale, unit = (1000.0, "mm") if ex.metric == "cartesian" else (1000.0, "mrad")
    if args.task == "figure8":
        task = ex.test_task
        head = (
            f"figure-8 {task.width:.2f} m x {task.height:.2f} m at {task.frequency:g} Hz, "
            "right hand"
        )
    else:
        head = f"whole body: squat with torso twist at {ex.test_task.frequency:g} Hz"
    lines = [
        f"{head}; control {1 / ex.train.dt:.0f} Hz, PD gains 4 Hz; test {ex.metric} RMS "
        f"over t >= {ex.rms_from} s of {ex.test.t[-1]:.1f} s",
    ]
    for name, run in baselines.items():
        lines.append(f"{name:22s} RMS {scale * ex.score(run):8.3f} {unit}")
    for c in checkpoints:
        lines.append(f"lwppr after {c:4.0f} s     RMS {scale * curve.rms[c]:8.3f} {unit}")
    lines.append(
        f"learner: {learner.n_inputs} inputs, {learner.outputs.size} torques, "
        f"{learner.n_receptive_fields} RFs; in the control loop lookup "
        f"{curve.n_updates / curve.lookup_seconds:.0f} Hz, update "
        f"{curve.n_updates / curve.update_seconds:.0f} Hz"
    )
    text = "\n".join(lines)
    print(text)
    out = write_id_recording(args.out, ex, baselines, curve, text, t_from=ex.rms_from)
    print(f"wrote {out} in {time.perf_counter() - t0:.1f} s (open with: rerun {out})")


if __name__ == "__main__":
    main()
