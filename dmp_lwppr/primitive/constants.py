"""The constants of a movement primitive, written once.

:class:`PrimitiveConstants` is a frozen dataclass with one field per constant of eq. (9)
and of the fitting (``docs/formulation.md`` section 2)::

    tau z' = a_z (b_z (g - y) - z),     tau y' = a_y (f(s, v) + z)
    tau s' = a_s (-s + (1 - s) b (g_c - r)^2 / A^2),  tau r' = a_r (g_c - r)
    tau v' = a_v (b_v (g_c - x) - v),   tau x' = v

with ``a_z = 4 a_y b_z`` and ``a_v = 4 b_v`` (critical damping) unless given. Each
field's metadata is a :class:`Constant` (meaning, unit, validation, how a file stores it,
its value in a file that predates it). That one list drives :meth:`Primitive.fit
<dmp_lwppr.primitive.dmp.Primitive.fit>` (:func:`resolve_params`), the ``/constants``
group of a primitive file (:func:`write_constants`, :func:`read_constants`) and the flags
of ``dmp-lwppr fit`` (:data:`CONSTANTS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

#: Canonical-system constants (eq. 9), per unit of ``tau`` (``docs/decisions.md``, decision 6).
DEFAULT_A_S = 20.0
DEFAULT_A_R = 2.5
DEFAULT_B = 8.0
DEFAULT_B_V = 3.0
#: Largest integration substep, as a fraction of ``tau``.
DEFAULT_MAX_STEP = 2e-3
#: Smoothing bandwidth of the demonstration, as a fraction of its duration
#: (:mod:`dmp_lwppr.primitive.derivatives`; ``docs/decisions.md``, decision 9).
DEFAULT_BANDWIDTH = 0.003
#: Boundary conditions of the smoothing spline: ``"rest"`` (zero velocity and acceleration
#: at both ends, the default: a demonstration starts and ends at rest) or ``"free"``
#: (natural boundary conditions).
ENDS = ("rest", "free")

POLICIES = ("proportional", "fixed")
OPPOSITE_GOAL = ("fixed", "mirror", "raise")
#: Kernel input of the forcing terms' receptive fields: ``"time"`` (default),
#: :func:`~dmp_lwppr.primitive.forcing.phase_warp` of ``s``, close to the fraction of the
#: movement time, so that RFs of one width resolve the same time span anywhere in the
#: movement; ``"s"``, the phase itself (schema-1 files), whose RFs are wide in time where
#: ``s`` moves slowly (both ends).
PHASE_INPUTS = ("time", "s")
#: Width of the forcing terms' RFs: ``"loo"`` (default: ``init_D`` scaled per joint to
#: minimise the block leave-out error of the forcing term's prediction,
#: :func:`~dmp_lwppr.primitive.width.fit_width`; ``init_D`` is the centre of the search)
#: or ``"fixed"`` (the regressor's ``init_D``, and files written before the choice).
RF_WIDTHS = ("fixed", "loo")

#: Default transformation constants (per unit of tau); a_z = 4 a_y b_z unless given.
DEFAULT_A_Y = 1.0
DEFAULT_B_Z = 6.25
DEFAULT_AMPLITUDE_THRESHOLD = 0.2
#: Duration (s) beyond which the smoothing bandwidth and the RF widths stop growing with the
#: demonstration: a fast sub-movement lasts about 0.1 s however long the recording.
DEFAULT_TIME_SCALE = 2.0
#: Floor of the RF density maps (:func:`~dmp_lwppr.primitive.forcing.rf_density_map`).
DEFAULT_DENSITY_FLOOR = 0.25

#: Default LWPPR parameters for the forcing terms (split mode, kernel on s, slope on v).
DEFAULT_REGRESSOR_PARAMS: dict[str, Any] = {
    "init_D": 20000.0, "w_gen": 0.05, "w_cutoff": 1e-5, "init_S2": 1e-6,
}  # fmt: skip

#: Kinds of constant (their validation and storage): a positive float, a positive float
#: whose default (None) is computed from the other constants, a non-negative
#: float, one of ``choices``, a positive float or None, a floor in (0, 1] or None, a
#: non-negative fraction or ``"gcv"``.
KINDS = (
    "positive",
    "derived",
    "non_negative",
    "choice",
    "optional_positive",
    "floor",
    "bandwidth",
)
_REQUIRED = "required"
_PER_TAU = "per unit of tau"


@dataclass(frozen=True)
class Constant:
    """What is known of one constant of a primitive.

    Attributes
    ----------
    name : str
        Keyword of :meth:`Primitive.fit`, key of ``Primitive.params``, attribute of the
        file's ``/constants`` group; the CLI flag is :attr:`flag`.
    default : float, str or None
        Default value (None: derived from others, or "none", see ``meaning``).
    meaning : str
        One line for ``--help`` and the documentation.
    kind : str
        One of :data:`KINDS`.
    unit : str
        Unit (empty for a dimensionless number).
    choices : tuple of str
        Valid values of a ``"choice"`` constant.
    legacy : float, str or None
        Value in a file written before the constant existed (schema 1); ``"required"``
        if every file has it.
    default_text : str
        The default in words, when it is not simply :attr:`default` (a derived gain, a
        default that depends on another constant).
    """

    name: str
    default: Any
    meaning: str
    kind: str
    unit: str = ""
    choices: tuple[str, ...] = ()
    legacy: Any = _REQUIRED
    default_text: str = ""

    @property
    def flag(self) -> str:
        """The ``dmp-lwppr fit`` flag: ``--a-z`` for ``a_z``."""
        return "--" + self.name.replace("_", "-")

    @property
    def expected(self) -> str:
        """What a valid value is, for error messages."""
        return {
            "positive": "> 0",
            "derived": "> 0",
            "non_negative": ">= 0",
            "choice": f"one of {self.choices}",
            "optional_positive": "> 0 or 'none'",
            "floor": "in (0, 1] or 'none'",
            "bandwidth": ">= 0 or 'gcv'",
        }[self.kind]

    def check(self, value: Any) -> Any:
        """``value`` validated (positive numbers as float); ``ValueError`` naming it."""
        name, kind = self.name, self.kind
        if kind == "derived" and value is None:
            return None  # computed from the other gains by PrimitiveConstants.resolve
        if kind in ("positive", "derived") or (kind == "optional_positive" and value is not None):
            from dmp_lwppr._validation import positive  # numpy: not for ``--help``

            return positive(name, value)
        if kind == "non_negative":
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a non-negative number, got {value!r}")
            return float(value)
        if kind == "choice":
            if value not in self.choices:
                raise ValueError(f"{name}: expected one of {self.choices}, got {value!r}")
            return value
        if kind == "floor" and value is not None:
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (number and 0 < value <= 1):
                raise ValueError(f"{name}: expected None or a floor in (0, 1], got {value!r}")
        if kind == "bandwidth":
            number = isinstance(value, int | float) and math.isfinite(value) and value >= 0
            if not (value == "gcv" or number):
                raise ValueError(f"{name}: expected a non-negative number or 'gcv', got {value!r}")
        return value

    @property
    def help(self) -> str:
        """``meaning, unit (default ...)``: the CLI flag's help."""
        unit = f", {self.unit}" if self.unit else ""
        default = self.default_text or ("none" if self.default is None else f"{self.default:g}"
                                        if isinstance(self.default, float) else self.default)  # fmt: skip
        return f"{self.meaning}{unit} (default {default})"

    def to_attr(self, value: Any) -> float | str:
        """The value as the file stores it: a float, a string, ``"none"`` for None."""
        if value is None:
            return "none"
        if self.kind == "choice" or value == "gcv":
            return str(value)
        return float(value)


def _c(default: Any, meaning: str, kind: str, **more: Any) -> Any:
    """A :class:`PrimitiveConstants` field described by a :class:`Constant`."""
    return field(default=default, metadata={"constant": (default, meaning, kind, more)})


@dataclass(frozen=True)
class PrimitiveConstants:
    """Every constant of a primitive (eq. 9 and the fitting), resolved and validated.

    Build with :meth:`resolve` (defaults filled in, derived gains computed, values
    checked); :meth:`as_params` is ``Primitive.params``. Per unit of ``tau`` means the
    gain multiplies a derivative with respect to ``t / tau``.

    Examples
    --------
    >>> c = PrimitiveConstants.resolve({"b_z": 5.0})
    >>> c.a_z, c.a_v
    (20.0, 12.0)
    """

    a_z: float | None = _c(None, "transformation gain a_z of eq. (9)", "derived", unit=_PER_TAU,
                           default_text="4 a_y b_z")  # fmt: skip
    b_z: float = _c(DEFAULT_B_Z, "transformation gain b_z of eq. (9)", "positive")
    a_y: float = _c(DEFAULT_A_Y, "transformation gain a_y of eq. (9)", "positive", unit=_PER_TAU)
    a_s: float = _c(DEFAULT_A_S, "phase gain a_s of eq. (9)", "positive", unit=_PER_TAU)
    a_r: float = _c(DEFAULT_A_R, "goal-tracker gain a_r of eq. (9)", "positive", unit=_PER_TAU)
    b: float = _c(DEFAULT_B, "phase drive b of eq. (9)", "positive")
    a_v: float | None = _c(None, "scaling gain a_v of eq. (9)", "derived", unit=_PER_TAU,
                           default_text="4 b_v")  # fmt: skip
    b_v: float = _c(DEFAULT_B_V, "scaling gain b_v of eq. (9)", "positive")
    max_step: float = _c(DEFAULT_MAX_STEP, "largest integration substep, as a fraction of tau",
                         "positive")  # fmt: skip
    amplitude_threshold: float = _c(
        DEFAULT_AMPLITUDE_THRESHOLD,
        "|g - y0| / range of motion below which a joint gets the 'fixed' policy",
        "non_negative",
    )
    opposite_goal: str = _c("fixed", "what a proportional joint does with a goal on the "
                            "other side of its start", "choice", choices=OPPOSITE_GOAL)  # fmt: skip
    bandwidth: float | str = _c(DEFAULT_BANDWIDTH, "smoothing of the demonstration, fraction "
                                "of its duration, or gcv (generalised cross-validation)",
                                "bandwidth")  # fmt: skip
    ends: str = _c("rest", "ends of the smoothed demonstration: rest (zero velocity and "
                   "acceleration there) or free (natural spline ends)", "choice",
                   choices=ENDS, legacy="free", default_text="rest; free with bandwidth gcv")  # fmt: skip
    phase_input: str = _c("time", "kernel input of the receptive fields: time (the phase "
                          "warped to the fraction of the movement) or s (the phase)",
                          "choice", choices=PHASE_INPUTS, legacy="s")  # fmt: skip
    rf_density: float | None = _c(DEFAULT_DENSITY_FLOOR, "floor of the RF density maps in "
                                  "(0, 1], or none for RFs of one width", "floor", legacy=None,
                                  default_text="0.25; none with phase input s")  # fmt: skip
    time_scale: float | None = _c(DEFAULT_TIME_SCALE, "duration beyond which the bandwidth "
                                  "and the RF widths are absolute, or none (always relative "
                                  "to the duration)", "optional_positive", unit="s",
                                  legacy=None)  # fmt: skip
    rf_width: str = _c("loo", "width of the forcing terms' RFs: fixed (the regressor's "
                       "init_D) or loo (init_D scaled per joint by the block leave-out error "
                       "of the forcing term)", "choice", choices=RF_WIDTHS,
                       legacy="fixed")  # fmt: skip
    regressor: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def resolve(cls, params: Mapping[str, Any]) -> PrimitiveConstants:
        """Defaults, derived gains and checks applied to the keywords of ``Primitive.fit``.

        ``a_z`` defaults to ``4 a_y b_z``, ``a_v`` to ``4 b_v``; ``rf_density`` to None
        with ``phase_input="s"``; ``ends`` to ``"free"`` with ``bandwidth="gcv"``. The
        LWPPR parameters ``regressor`` are merged over :data:`DEFAULT_REGRESSOR_PARAMS`,
        with ``intercept=False``. ``policies`` is accepted and ignored (it is per joint).

        Raises
        ------
        ValueError
            For an unknown keyword or an invalid value, naming it.
        """
        known = (*NAMES, "policies", "regressor")
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise ValueError(f"params: unknown parameter(s) {unknown}, expected some of {known}")
        values = {c.name: c.default for c in CONSTANTS}
        if params.get("phase_input") == "s" and "rf_density" not in params:
            values["rf_density"] = None  # the density maps are defined on the time-like input
        if params.get("bandwidth") == "gcv" and "ends" not in params:
            values["ends"] = "free"  # scipy's GCV smoothing spline has natural ends
        values.update({k: v for k, v in params.items() if k in NAMES})
        values = {c.name: c.check(values[c.name]) for c in CONSTANTS}
        if values["a_z"] is None:
            values["a_z"] = 4.0 * values["a_y"] * values["b_z"]
        if values["a_v"] is None:
            values["a_v"] = 4.0 * values["b_v"]
        if values["bandwidth"] == "gcv" and values["ends"] != "free":
            raise ValueError("bandwidth: 'gcv' is only available with ends='free'")
        if values["rf_density"] is not None and values["phase_input"] != "time":
            raise ValueError("rf_density: needs phase_input='time' (use rf_density=None)")
        reg = dict(DEFAULT_REGRESSOR_PARAMS)
        user_reg = params.get("regressor")
        if user_reg is not None:
            if not isinstance(user_reg, Mapping):
                raise ValueError(
                    f"regressor: expected a dict of LWPPR parameters, got {user_reg!r}"
                )
            reg.update(user_reg)
        reg["intercept"] = False
        return cls(**values, regressor=reg)

    def as_params(self) -> dict[str, Any]:
        """The constants as a dict (``Primitive.params``), ``regressor`` a dict too."""
        out = {c.name: getattr(self, c.name) for c in CONSTANTS}
        out["regressor"] = dict(self.regressor)
        return out


#: Every constant of :class:`PrimitiveConstants` (all its fields but ``regressor``).
CONSTANTS: tuple[Constant, ...] = tuple(
    Constant(f.name, d, meaning, kind, **more)
    for f in fields(PrimitiveConstants)
    if "constant" in f.metadata
    for d, meaning, kind, more in (f.metadata["constant"],)
)
NAMES: tuple[str, ...] = tuple(c.name for c in CONSTANTS)
BY_NAME: dict[str, Constant] = {c.name: c for c in CONSTANTS}


def resolve_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """``Primitive.params`` for the keywords of ``Primitive.fit`` (see
    :meth:`PrimitiveConstants.resolve`)."""
    return PrimitiveConstants.resolve(params).as_params()


def write_constants(group: Any, params: Mapping[str, Any]) -> None:
    """Store every constant of ``params`` as an attribute of the HDF5 ``group``."""
    for c in CONSTANTS:
        group.attrs[c.name] = c.to_attr(params[c.name])


def read_constants(group: Any, label: str) -> dict[str, Any]:
    """The constants stored by :func:`write_constants` in ``group`` of file ``label``.

    A constant missing from the file takes its :attr:`Constant.legacy` value (schema 1).

    Raises
    ------
    dmp_lwppr.FileFormatError
        For a missing or invalid attribute, naming the file and the attribute.
    """
    from dmp_lwppr.recording import _h5

    out: dict[str, Any] = {}
    for c in CONSTANTS:
        if c.name not in group.attrs and c.legacy != _REQUIRED:
            out[c.name] = c.legacy
            continue
        raw = group.attrs.get(c.name)
        raw = raw.decode("utf-8", "replace") if isinstance(raw, bytes) else raw
        if (c.kind in ("optional_positive", "floor") and raw == "none") or (
            c.kind == "bandwidth" and raw == "gcv"
        ):
            value = None if raw == "none" else raw
        else:
            value = _h5.read_scalar(group, c.name, str if c.kind == "choice" else float)
        try:
            out[c.name] = c.check(value)
        except ValueError:
            raise _h5.FileFormatError(
                f"{label}: attribute '/constants@{c.name}' is {value!r}, expected {c.expected}"
            ) from None
    return out
