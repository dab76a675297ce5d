"""Argument checks shared by the public functions: each error names the argument."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def as_float_array(
    name: str,
    value: Any,
    *,
    ndim: int | tuple[int, ...] | None = None,
    min_rows: int = 0,
    finite: bool = True,
) -> np.ndarray:
    """Convert ``value`` to a float64 array, checking dimensions and finiteness.

    Parameters
    ----------
    name : str
        Argument name, used in the error message.
    value : array_like
        The input.
    ndim : int or tuple of int, optional
        Allowed numbers of dimensions.
    min_rows : int, default 0
        Minimum length of the first axis.
    finite : bool, default True
        Reject NaN and infinite values.

    Returns
    -------
    numpy.ndarray
        float64 array (a copy only when conversion requires one).

    Raises
    ------
    ValueError
        Naming ``name`` and what is wrong with it.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be read as numbers ({exc})") from None
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if arr.ndim not in allowed:
            want = " or ".join(str(a) for a in allowed)
            raise ValueError(f"{name}: expected {want} dimension(s), got shape {arr.shape}")
    if arr.ndim >= 1 and arr.shape[0] < min_rows:
        raise ValueError(f"{name}: needs at least {min_rows} rows, got {arr.shape[0]}")
    if finite and arr.size and not np.all(np.isfinite(arr)):
        bad = tuple(np.argwhere(~np.isfinite(arr))[0].tolist())
        raise ValueError(f"{name}: non-finite value {float(arr[bad])!r} at index {bad}")
    return arr


def positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """``value`` as a finite float greater than zero (or at least zero).

    Parameters
    ----------
    name : str
        Argument name, used in the error message.
    value : float-like
        The input.
    allow_zero : bool, default False
        Accept 0.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        ``"{name}: must be a positive finite number, got {value!r}"``.

    Examples
    --------
    >>> positive("dt", 0.01)
    0.01
    >>> positive("dt", -1)
    Traceback (most recent call last):
    ...
    ValueError: dt: must be a positive finite number, got -1
    """
    what = "non-negative" if allow_zero else "positive"
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a {what} finite number, got {value!r}") from None
    if not math.isfinite(val) or val < 0 or (val == 0 and not allow_zero):
        raise ValueError(f"{name}: must be a {what} finite number, got {value!r}")
    return val


def positive_array(
    name: str, value: Any, *, ndim: int | tuple[int, ...] | None = None
) -> np.ndarray:
    """:func:`as_float_array` whose every element is a finite number greater than zero."""
    arr = as_float_array(name, value, ndim=ndim)
    if arr.size and not np.all(arr > 0):
        bad = tuple(np.argwhere(~(arr > 0))[0].tolist())
        raise ValueError(f"{name}: must be positive, got {float(arr[bad])!r} at index {bad}")
    return arr


#: Most RK4 substeps one call may integrate (a rollout, a streaming step, the learning
#: targets of a fit): about 10 s for one joint, so a tiny ``max_step``, a huge ``dt`` or
#: a huge duration is refused at once instead of hanging.
MAX_SUBSTEPS = 10_000_000


def check_substeps(what: str, n_steps: float, substeps: float, detail: str = "") -> None:
    """Refuse ``n_steps * substeps`` above :data:`MAX_SUBSTEPS` (floats: no overflow).

    Parameters
    ----------
    what : str
        The call, for the message (``"rollout"``, ``"step"``).
    n_steps : float
        Output steps.
    substeps : float
        RK4 substeps per step (``dt / (max_step tau)``, before rounding up).
    detail : str
        What gave these numbers (``"dt 1e+08 s, max_step 0.002, tau 1.2 s"``).

    Raises
    ------
    ValueError
        Naming the numbers and the limit.
    """
    per = max(1.0, math.ceil(substeps)) if math.isfinite(substeps) else substeps
    total = n_steps * per
    if not total <= MAX_SUBSTEPS:  # also NaN
        raise ValueError(
            f"{what}: {n_steps:.4g} step(s) of {per:.4g} RK4 substep(s) is {total:.4g} "
            f"substeps, more than the {MAX_SUBSTEPS:.0e} allowed"
            + (f" ({detail})" if detail else "")
            + "; use a larger max_step or dt, or a shorter duration"
        )


#: Largest time stamp magnitude, s: 2^63 ns (rerun's time line, integer nanoseconds, and
#: any int64-nanosecond clock), about 292 years.
MAX_TIME_S = 9.2e9


def check_times(name: str, t: np.ndarray) -> None:
    """Refuse time stamps beyond +-:data:`MAX_TIME_S` (they overflow integer nanoseconds).

    Raises
    ------
    ValueError
        Naming ``name`` and the first offending value.
    """
    bad = np.flatnonzero(~(np.abs(t) <= MAX_TIME_S))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name}: {float(t[i])!r} s at index {i} is beyond +-{MAX_TIME_S:g} s "
            "(292 years, the range of int64 nanoseconds)"
        )


#: Characters a joint name may not contain: they separate fields on the command line
#: (``--goal name=value,...``) and levels of HDF5 and rerun entity paths.
JOINT_NAME_FORBIDDEN = ",=/\n\r\t"


def joint_name_problem(name: Any) -> str | None:
    """Why ``name`` is not a valid joint name, or None if it is.

    A joint name is a non-empty string without white space at either end and without any
    of :data:`JOINT_NAME_FORBIDDEN`; every writer and reader of the project applies this
    one rule, so a file is never written that its own reader would refuse.
    """
    if not isinstance(name, str) or not name.strip():
        return "names must be non-empty strings"
    if name != name.strip() or any(c in name for c in JOINT_NAME_FORBIDDEN):
        return "names may not contain ',', '=', '/', line breaks or white space at either end"
    return None
