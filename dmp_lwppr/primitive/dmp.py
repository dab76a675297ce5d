"""Movement primitives: one copy of the paper's eq. (9) per joint, LWPPR as forcing term.

For each joint ``j`` (all joints are lanes of one vectorised state; ``docs/formulation.md``
section 2)::

    tau z' = a_z (b_z (g - y) - z)                     transformation system
    tau y' = a_y (f(s, v) + z)
    tau s' = a_s (-s + (1 - s) b (g_c - r)^2 / A^2)    canonical system, on g_c
    tau r' = a_r (g_c - r)                             (dmp_lwppr.primitive.canonical)
    tau v' = a_v (b_v (g_c - x) - v)
    tau x' = v
    f(s, v) = sum_k w_k(x) beta_k v / sum_k w_k(x)     LWPPR in split mode (eq. 8),
    x = W_j(u(s)),  u(s) = (ln b - ln(s / (1 - s))) / (2 a_r)     RF input, a function of s

with ``A = g_c - y0``, critical damping ``a_z = 4 a_y b_z`` and ``a_v = 4 b_v``,
``s(0) = b / (1 + b)``, ``r = x = y = y0``, ``z = v = 0`` at ``t = 0``. ``tau`` multiplies
every derivative: the speed factor divides ``tau``. Units: ``y, r, x, g`` in joint units
(rad), ``z, f, v`` in joint units per unit of ``tau``, ``s`` dimensionless, ``tau`` in s.

Amplitude policies (``docs/formulation.md``, "degenerate amplitude"): a ``proportional``
joint has ``g_c = g`` (the movement scales with ``g - y0``); a ``fixed`` joint has
``g_c = y0 + A_ref`` with ``A_ref`` its demonstrated range of motion signed towards its
largest excursion (the shape is kept and only shifted). A new goal on the other side of
the start from the demonstrated goal for a proportional joint is handled as
``opposite_goal`` says: ``"fixed"`` (that joint runs with the demonstrated amplitude),
``"mirror"`` (scale by the negative ratio: the shape is mirrored) or ``"raise"``.

:class:`Primitive` is the user-facing class; its parts live in sibling modules:
:mod:`.constants` (:class:`~dmp_lwppr.primitive.constants.PrimitiveConstants`, the one
list of constants), :mod:`.forcing` (RF tables, phase warp, density maps),
:mod:`.learning` (learning targets), :mod:`.state` (:class:`PrimitiveState`, streaming)
and :mod:`.storage` (HDF5 files). Their public names stay importable from here.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dmp_lwppr._validation import MAX_TIME_S, check_substeps, positive
from dmp_lwppr.primitive import _kernels as _k
from dmp_lwppr.primitive.constants import (
    DEFAULT_A_Y,
    DEFAULT_AMPLITUDE_THRESHOLD,
    DEFAULT_B_Z,
    DEFAULT_DENSITY_FLOOR,
    DEFAULT_REGRESSOR_PARAMS,
    DEFAULT_TIME_SCALE,
    OPPOSITE_GOAL,
    PHASE_INPUTS,
    POLICIES,
    PrimitiveConstants,
    resolve_params,
)
from dmp_lwppr.primitive.derivatives import check_samples
from dmp_lwppr.primitive.forcing import (
    DENSITY_NODES,
    ForcingTable,
    apply_density_map,
    phase_warp,
    rf_density_map,
)
from dmp_lwppr.primitive.learning import (
    LEARN_MAX,
    LEARN_MIN,
    _canonical,
    _joint_names,
    _joint_scales,
    _scaled,
    _targets,
    _warp,
    joint_vector,
    learning_grid,
    reproduction_errors,
)
from dmp_lwppr.primitive.state import (
    MIN_TAU,
    PrimitiveState,
    _check_finite,
    _initial_state,
    _time_constant,
)
from dmp_lwppr.primitive.storage import PRIMITIVE_SCHEMA_VERSION, read_primitive, save_primitive
from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.primitive.width import block_half_width, fit_width
from dmp_lwppr.recording import _files

__all__ = [
    "DEFAULT_A_Y", "DEFAULT_AMPLITUDE_THRESHOLD", "DEFAULT_B_Z", "DEFAULT_DENSITY_FLOOR",
    "DEFAULT_REGRESSOR_PARAMS", "DEFAULT_TIME_SCALE", "DENSITY_NODES", "LEARN_MAX",
    "LEARN_MIN", "MIN_TAU", "OPPOSITE_GOAL", "PHASE_INPUTS", "POLICIES",
    "PRIMITIVE_SCHEMA_VERSION", "ForcingTable", "Primitive", "PrimitiveConstants",
    "PrimitiveState", "apply_density_map", "learning_grid", "phase_warp",
    "reproduction_errors", "rf_density_map",
]  # fmt: skip

#: A proportional joint whose new ``|g - y0|`` is below this fraction of its demonstrated
#: amplitude is treated like an opposite goal (its canonical system would be degenerate).
_AT_START = 1e-9


class Primitive:
    """A learned multi-joint movement primitive (paper eq. 9 per joint).

    Build one with :meth:`fit` (from one demonstration) or :meth:`load`.

    Attributes
    ----------
    joint_names : tuple of str, length J
    n_joints : int
    y0, goal : ndarray, shape (J,)
        Demonstrated start and goal (smoothed first and last samples).
    canonical_goal, amplitude : ndarray, shape (J,)
        ``g_c`` and ``A = g_c - y0`` of the demonstration.
    range_of_motion : ndarray, shape (J,)
    tau : float
        Demonstration duration (s): the time constant at speed 1.
    policies : tuple of str
        ``"proportional"`` or ``"fixed"`` per joint.
    regressors : list of LWPPR
        One forcing term per joint.
    demo_t : ndarray, shape (N,)
        The demonstration's time grid (s).
    params : dict
        All constants (``a_z, b_z, a_y, a_s, a_r, b, a_v, b_v, max_step,
        amplitude_threshold, opposite_goal, bandwidth, ends, phase_input, rf_density,
        regressor``).
    density : tuple of ndarray or None
        The RF density maps ``(lo (J,), step (J,), values (J, G))`` (see
        :func:`rf_density_map`), or None.

    Examples
    --------
    One rest-to-rest demonstration of two joints, reproduced, then replayed twice as fast
    to a new elbow goal:

    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 201)
    >>> s = t**3 * (10 - 15 * t + 6 * t**2)  # minimum jerk
    >>> y = np.column_stack([0.8 * s, -0.4 * s + 0.1 * np.sin(np.pi * t) ** 2])
    >>> prim = Primitive.fit(t, y, joint_names=["shoulder", "elbow"])
    >>> repro = prim.rollout()
    >>> bool(np.max(np.abs(repro.y - y)) < 1e-3)  # rad
    True
    >>> fast = prim.rollout(speed=2.0, goal={"elbow": -0.6})
    >>> round(float(fast.t[-1]), 3), np.round(fast.y[-1], 3).tolist()
    (0.5, [0.8, -0.6])
    """

    def __init__(
        self,
        *,
        joint_names: Sequence[str],
        y0: np.ndarray,
        goal: np.ndarray,
        canonical_goal: np.ndarray,
        range_of_motion: np.ndarray,
        policies: Sequence[str],
        demo_t: np.ndarray,
        params: Mapping[str, Any],
        regressors: Sequence[Any],
        density: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.joint_names = tuple(joint_names)
        self.y0 = np.array(y0, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self.canonical_goal = np.array(canonical_goal, dtype=float)
        self.amplitude = self.canonical_goal - self.y0
        self.range_of_motion = np.array(range_of_motion, dtype=float)
        self.policies = tuple(policies)
        self.demo_t = np.array(demo_t, dtype=float)
        self.tau = float(self.demo_t[-1] - self.demo_t[0])
        self.params = dict(params)
        self.regressors = list(regressors)
        self.canonical = _canonical(self.params)
        self._c = self.canonical.constants(a_z=self.params["a_z"], b_z=self.params["b_z"],
                                           a_y=self.params["a_y"])  # fmt: skip
        self.density = density
        self._table = ForcingTable.from_regressors(self.regressors, warp=_warp(self.params),
                                                   density=density)  # fmt: skip
        self._rf = self._table.packed()
        self._proportional = np.array([p == "proportional" for p in self.policies])

    @property
    def n_joints(self) -> int:
        """Number of joints J."""
        return len(self.joint_names)

    @property
    def constants(self) -> PrimitiveConstants:
        """The constants as a :class:`~dmp_lwppr.primitive.constants.PrimitiveConstants`
        (:attr:`params` holds them as a dict)."""
        return PrimitiveConstants(**self.params)

    @property
    def forcing_table(self) -> ForcingTable:
        """The padded receptive-field arrays the integrators use."""
        return self._table

    def __repr__(self) -> str:
        nrf = self._table.nrf.tolist()
        return (f"Primitive({self.n_joints} joints, tau={self.tau:.3f} s, "
                f"receptive fields per joint={nrf})")  # fmt: skip

    # ---- learning -----------------------------------------------------------------

    @classmethod
    def fit(
        cls, t: Any, Y: Any, joint_names: Sequence[str] | None = None, **params: Any
    ) -> Primitive:
        """Learn a primitive from one demonstration.

        Parameters
        ----------
        t : array_like, shape (N,)
            Strictly increasing sample times in seconds (uneven spacing allowed), N >= 5.
        Y : array_like, shape (N, J) or (N,)
            Joint positions.
        joint_names : sequence of str, optional
            Unique names (default ``joint0 ...``).
        **params
            ``a_y, b_z, a_z`` (transformation; ``a_z`` defaults to ``4 a_y b_z``),
            ``a_s, a_r, b, b_v, a_v`` (canonical; ``a_v`` defaults to ``4 b_v``),
            ``max_step`` (largest RK4 substep / tau), ``amplitude_threshold`` (fraction of
            the range below which ``|g - y0|`` makes a joint ``fixed``), ``policies``
            (one policy, ``{name: policy}`` or a sequence), ``opposite_goal``
            (``"fixed" | "mirror" | "raise"``), ``bandwidth`` (smoothing, fraction of the
            duration, or ``"gcv"``), ``ends`` (``"rest"``: the demonstration starts and
            ends at rest, its smoothed velocity and acceleration are zero there;
            ``"free"``: natural spline ends, the default with ``bandwidth="gcv"``),
            ``phase_input`` (kernel input of the RFs, ``"time"`` or ``"s"``, see
            :data:`PHASE_INPUTS`), ``rf_density`` (floor of the RF density
            maps in (0, 1], default 0.25, or None for RFs of one width; needs
            ``phase_input="time"``, and defaults to None with ``"s"``), ``time_scale``
            (s, default 2: a longer demonstration gets the bandwidth and RF widths of
            ``time_scale`` seconds in absolute time; None: always relative to the
            duration), ``rf_width`` (``"loo"``, the default: ``init_D`` scaled per joint to
            minimise the block leave-out error of the forcing term, see :mod:`.width`;
            ``"fixed"``: the regressor's ``init_D``), ``regressor`` (dict of LWPPR parameters).

        Returns
        -------
        Primitive

        Raises
        ------
        ValueError
            NaN, too few samples, time not increasing, shape mismatch, bad parameter; the
            message names the argument.
        """
        t, Y = check_samples(t, Y)
        names = _joint_names(joint_names, Y.shape[1])
        p = resolve_params(params)
        tg = _targets(t, Y, p, params.get("policies"), names)
        from dmp_lwppr.lwppr.regressor import LWPPR

        bw, reg_params = _scaled(p, tg["_tau"])
        half = block_half_width(bw, tg["t"].shape[0])
        regressors = []
        for j in range(Y.shape[1]):
            x, v, f = tg["kernel_input"][:, j : j + 1], tg["v"][:, j : j + 1], tg["f_target"][:, j]
            kw = {**_joint_scales(v, f), **reg_params}
            if p["rf_width"] == "loo":
                regressors.append(fit_width(x, v, f, kw, half)[0])
            else:
                regressors.append(LWPPR(**kw).fit(x, f, U=v))
        return cls(
            joint_names=names, y0=tg["_y0"], goal=tg["_g"], canonical_goal=tg["_gc"],
            range_of_motion=tg["_rom"], policies=tg["_policies"], demo_t=t, params=p,
            regressors=regressors, density=tg["_density"],
        )  # fmt: skip

    def learning_targets(self, t: Any, Y: Any) -> dict[str, np.ndarray]:
        """The learning data of a demonstration, computed exactly as :meth:`fit` does.

        Uses this primitive's constants and policies; ``y0, g`` come from the given
        demonstration. Returns a dict with ``t`` (N,) and ``s, r, v, x, z, f_target``
        (N, J) (plus the smoothed ``y, yd`` and the RFs' kernel input ``u``, a fixed
        function of ``s``: see ``phase_input``). The regressor of joint ``j`` has kernel
        input ``u[:, j]``, regression input ``v[:, j]`` and output ``f_target[:, j]``.
        """
        t, Y = check_samples(t, Y)
        if Y.shape[1] != self.n_joints:
            raise ValueError(f"Y: has {Y.shape[1]} joints, the primitive has {self.n_joints}")
        tg = _targets(t, Y, self.params, dict(zip(self.joint_names, self.policies, strict=True)),
                      self.joint_names, density=self.density)  # fmt: skip
        return {k: v for k, v in tg.items() if not k.startswith("_")}

    # ---- goals and starts ---------------------------------------------------------

    def _vector(self, name: str, value: Any, default: np.ndarray) -> np.ndarray:
        return joint_vector(self.joint_names, name, value, default)

    def _lanes(
        self, goal: np.ndarray, start: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Canonical goals and ``1/A^2`` for a goal and start (policies, opposite_goal)."""
        demo_amp = self.goal - self.y0
        new_amp = goal - start
        prop = self._proportional.copy()
        switched: list[str] = []
        # a goal (numerically) at the start counts as opposite: 1/A^2 would overflow
        at_start = np.abs(new_amp) <= _AT_START * np.abs(demo_amp)
        opposite = prop & ((new_amp * demo_amp <= 0) | at_start)
        rule = self.params["opposite_goal"]
        for j in np.flatnonzero(opposite):
            name = self.joint_names[j]
            if rule == "raise" or (rule == "mirror" and at_start[j]):
                raise ValueError(
                    f"goal: joint {name!r} is proportional and its new goal {goal[j]!r} is "
                    f"{'at' if at_start[j] else 'on the other side of'} its start "
                    f"{start[j]!r} (demonstrated goal - start = {demo_amp[j]!r}); "
                    f"opposite_goal={rule!r}"
                )
            if rule == "fixed":
                prop[j] = False
                switched.append(name)
        # fixed joints (and proportional ones switched by opposite_goal="fixed") keep the
        # demonstrated amplitude A = g_c - y0
        gc = np.where(prop, goal, start + self.amplitude)
        amp = gc - start
        return goal.astype(float), gc, 1.0 / (amp * amp), switched

    # ---- generation ---------------------------------------------------------------

    def rollout(
        self,
        goal: Any = None,
        start: Any = None,
        speed: float = 1.0,
        duration: float | None = None,
        dt: float | None = None,
    ) -> Trajectory:
        """Integrate the movement system from ``start`` towards ``goal``.

        Parameters
        ----------
        goal, start : array_like (J,) or dict {joint name: value}, optional
            Defaults: the demonstrated goal and start (joints missing from a dict keep it).
        speed : float
            Speed factor (> 1 faster): ``tau = self.tau / speed``.
        duration : float, optional
            Seconds to generate; default ``self.tau / speed``.
        dt : float, optional
            Output step (s); default the demonstration's mean step / ``speed``. Each step is
            integrated with ``ceil(dt / (max_step tau))`` fourth-order Runge-Kutta substeps
            (classical for ``y, z, r, v, x``; Lawson's integrating-factor form for ``s``).

        Returns
        -------
        Trajectory
            ``t = 0, dt, ...`` up to ``duration``; ``y, yd, ydd`` and states
            ``s, r, v, x, z, f``, all (M, J). ``metadata["opposite_goal_fixed"]`` lists the
            joints run with fixed amplitude because of an opposite goal.
        """
        speed = positive("speed", speed)
        tau = _time_constant(self.tau, speed)
        duration = tau if duration is None else positive("duration", duration)
        mean_step = self.tau / (self.demo_t.shape[0] - 1)
        dt = mean_step / speed if dt is None else positive("dt", dt)
        if not dt > 0:
            raise ValueError(f"speed: {speed!r} makes the default step {dt!r} s vanish")
        if duration > MAX_TIME_S:
            raise ValueError(f"duration: {duration!r} s is beyond {MAX_TIME_S:g} s (292 years)")
        ratio = duration / dt
        if not math.isfinite(ratio):
            raise ValueError(
                f"duration: {duration!r} s in steps of {dt!r} s is not a number of steps"
            )
        steps_f = math.floor(ratio + 1e-9)
        sub_f = dt / tau / self.params["max_step"] - 1e-9
        detail = f"duration {duration:g} s, dt {dt:g} s, tau {tau:g} s, max_step {self.params['max_step']:g}"
        _files.check_bytes(  # t, y, yd, ydd and six states, float64
            "rollout", f"{steps_f + 1:.4g} samples x {self.n_joints} joint(s) ({detail})",
            8.0 * (steps_f + 1) * (1 + 9 * self.n_joints),
        )  # fmt: skip
        check_substeps("rollout", max(steps_f, 1.0), sub_f, detail)
        n_steps = int(steps_f)
        start_v = self._vector("start", start, self.y0)
        goal_v = self._vector("goal", goal, self.goal)
        g, gc, inv_a2, switched = self._lanes(goal_v, start_v)
        st = _initial_state(start_v, self.params["b"])
        substeps = max(1, math.ceil(sub_f))
        rec = _k.rollout(st, n_steps, substeps, dt, tau, (g, gc, inv_a2), self._c, self._rf)
        _check_finite("rollout", rec, self.joint_names, dt)
        states = {name: rec[i] for i, name in enumerate(_k.STATE_ROWS) if name != "y"}
        states["f"] = rec[8]
        return Trajectory(
            t=np.arange(n_steps + 1) * dt, y=rec[0], yd=rec[6], ydd=rec[7],
            joint_names=self.joint_names, states=states, goal=g, start=start_v, speed=speed,
            tau=tau, metadata={"opposite_goal_fixed": ",".join(switched), "substeps": substeps},
        )  # fmt: skip

    def start(self, goal: Any = None, start: Any = None, speed: float = 1.0) -> PrimitiveState:
        """A streaming integrator at ``t = 0``; see :class:`PrimitiveState`."""
        return PrimitiveState(self, goal=goal, start=start, speed=speed)

    # ---- files --------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the primitive to an HDF5 file of kind ``primitive`` (schema 2), atomically.

        The layout is in :mod:`dmp_lwppr.primitive.storage` and ``docs/formats.md``.
        """
        save_primitive(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Primitive:
        """Read a primitive written by :meth:`save` (schema 1 or 2).

        Raises
        ------
        dmp_lwppr.FileFormatError
            If the file is missing, of another kind or version, or inconsistent; the message
            names the file and the field.
        """
        return cls(**read_primitive(path))
