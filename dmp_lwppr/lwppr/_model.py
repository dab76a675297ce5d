"""The state of a fitted LWPPR model: RF sets, the prediction's compact copy, exports.

:class:`RFSet` holds the receptive fields of one output in the contiguous arrays of
:mod:`dmp_lwppr.lwppr._layout` (normalised units), trained in streaming by
:func:`stream_one` (one output) or :meth:`RFLists.stream` (all outputs in one kernel
call over typed lists); :class:`PredictCache` is the compact
copy of the trusted RFs that prediction reads; :func:`predict_sets` evaluates eq. (8)
(and eq. P1) from either; :func:`local_models` exports one output's trusted RFs in raw
units as :class:`LocalModels`, whose ``predict`` is a NumPy reference of eq. (8)::

    yhat(x, u) = sum_k w_k (b0_k + beta_k^T (u - ubar_k)) / sum_k w_k,
    w_k = exp(-0.5 (x - c_k)^T D_k (x - c_k)) > w_cutoff.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dmp_lwppr.lwppr import _kernels as kr
from dmp_lwppr.lwppr._kernels_ipls import new_pl


@dataclass(frozen=True)
class LocalModels:
    """The trusted receptive fields of one output, in raw (unnormalised) units.

    The prediction is ``sum_k w_k (b0_k + beta_k^T (u - u_mean_k)) / sum_k w_k`` over the
    RFs with ``w_k = exp(-0.5 (x - c_k)^T D_k (x - c_k)) > w_cutoff``.

    Attributes
    ----------
    centers : ndarray, shape (K, d_x)
    D : ndarray, shape (K, d_x, d_x)
        Distance metrics in raw kernel-input units (1 / unit^2).
    beta : ndarray, shape (K, d_u)
        Slopes, output units per regression-input unit.
    b0 : ndarray, shape (K,)
        Local intercepts (0 without intercept), output units.
    u_mean : ndarray, shape (K, d_u)
        Centres of the local linear models (0 without intercept).
    n_data : ndarray, shape (K,)
        Effective (discounted) number of samples each RF was trained on.
    w_cutoff : float
        Activation threshold of the prediction.
    """

    centers: np.ndarray
    D: np.ndarray
    beta: np.ndarray
    b0: np.ndarray
    u_mean: np.ndarray
    n_data: np.ndarray
    w_cutoff: float

    def predict(self, X: np.ndarray, U: np.ndarray | None = None) -> np.ndarray:
        """Evaluate the exported models (reference implementation in NumPy).

        Parameters
        ----------
        X : ndarray, shape (n, d_x)
        U : ndarray, shape (n, d_u), optional
            Defaults to ``X``.

        Returns
        -------
        ndarray, shape (n,)
            0 where no RF is active.
        """
        X = np.atleast_2d(np.asarray(X, float))
        U = X if U is None else np.atleast_2d(np.asarray(U, float))
        d = X[:, None, :] - self.centers[None, :, :]
        q = np.einsum("nki,kij,nkj->nk", d, self.D, d)
        w = np.exp(-0.5 * q)
        w = np.where(w > self.w_cutoff, w, 0.0)
        yk = self.b0[None, :] + np.einsum("km,nkm->nk", self.beta, U[:, None, :] - self.u_mean)
        sw = w.sum(axis=1)
        return np.where(sw > 0, (w * yk).sum(axis=1) / np.where(sw > 0, sw, 1.0), 0.0)


class RFSet:
    """Receptive fields of one output: contiguous arrays grown by doubling.

    ``ipls`` (``local_model="incremental_pls"``): the projections ``PL`` (cap, NPL,
    max(d_u, MAX_PROJ)) replace the moments ``CC`` (then (cap, 0, 0)); else ``PL`` is
    (cap, 0, 0).
    """

    __slots__ = ("C", "MM", "V", "S", "CC", "PL", "K")
    ARRAYS = ("C", "MM", "V", "S", "CC", "PL")

    def __init__(self, dx: int, du: int, cap: int = 8, ipls: bool = False) -> None:
        self.C = np.zeros((cap, 2, dx))
        self.MM = np.zeros((cap, 4, dx, dx))
        self.V = np.zeros((cap, kr.NV, du))
        self.S = np.zeros((cap, kr.NS))
        self.CC = np.zeros((cap, 0, 0) if ipls else (cap, du, du))
        self.PL = new_pl(cap, du, ipls)
        self.K = 0

    def reserve(self, cap: int, names: tuple[str, ...] = ARRAYS) -> None:
        old = self.C.shape[0]
        if cap <= old:
            return
        new = max(cap, 2 * old)
        for name in names:
            a = getattr(self, name)
            b = np.zeros((new,) + a.shape[1:])
            b[: self.K] = a[: self.K]
            setattr(self, name, b)

    def allocate(
        self, data: tuple[np.ndarray, np.ndarray, np.ndarray], P: np.ndarray, M0: np.ndarray
    ) -> float:
        """Batch allocation (paper 2.4) from no RF; returns the samples ``max_rfs`` blocked.

        ``data = (Xn (n, d_x), Un (n, d_u), Y (n,))`` in normalised units.
        """
        Xn, Un, Y = data
        self.reserve(min(Xn.shape[0], int(P[kr.P_MAX_RFS])))
        blocked = np.zeros(1)
        self.K = kr.allocate_batch(
            Xn, Un, Y, 0, self.C, self.MM, self.V, self.S, self.CC, P, M0, blocked
        )
        return float(blocked[0])

    def fit_moments(
        self, data: tuple[np.ndarray, np.ndarray, np.ndarray], P: np.ndarray, em: tuple[int, float]
    ) -> int:
        """Batch local models of the allocated RFs: weighted moments, EM (or PLS), LOO traces.

        ``em = (max_iter, tol)``; returns the largest number of EM iterations an RF used.
        """
        Xn, Un, Y = data
        K, n, du = self.K, Un.shape[0], Un.shape[1]
        Wsum, Ysum, Cyy, Nd = (np.zeros(K) for _ in range(4))
        sums = (Wsum, np.zeros((K, du)), Ysum, np.zeros((K, du, du)), np.zeros((K, du)), Cyy, Nd)
        Wmat = np.empty((K, n)) if K * n <= 20_000_000 else np.empty((0, 0))
        kr.batch_moments(Xn, Un, Y, K, self.C, self.MM, P, *sums, Wmat)
        it = kr.em_moments(K, self.V, self.S, self.CC, P, *sums, em[0], em[1])
        kr.loo_traces(Xn, Un, Y, K, self.C, self.MM, self.V, self.S, P, Wmat)
        self.S[:K, kr.S_LAM] = float(P[kr.P_FINAL_LAMBDA])
        return int(it)


#: The arrays :func:`share_moments` shares: centres and metric, metric traces, moments.
SHARED_ARRAYS = ("C", "MM", "CC")


def share_moments(sets: list[RFSet]) -> None:
    """Let the empty RF sets of all outputs share ``C, MM, CC`` (one array each).

    Valid when the RFs of every output are the same, i.e. they depend on the inputs
    only: a fixed metric (``update_D`` False) and no pruning (``w_prune >= 1``), or one
    metric per RF learned from all outputs (``shared_rfs``,
    :func:`~dmp_lwppr.lwppr._kernels_multi._update_shared_rf`). Then
    one output keeps the moments ``sum w ut ut^T`` of an RF for all
    (:func:`~dmp_lwppr.lwppr._kernels_multi.partial_fit_outputs`): the O(d_u^2) update
    per RF and sample is done once instead of once per output, and the memory of
    ``MM`` and ``CC`` (``5 d^2`` floats per RF) is held once.
    """
    if any(rs.K for rs in sets):
        raise ValueError("share_moments: the RF sets must be empty")
    _alias_shared(sets)


def share_equal(sets: list[RFSet]) -> None:
    """Let RF sets with the same RFs (batch ``fit``, a loaded file) share ``C, MM, CC``.

    Raises
    ------
    ValueError
        If an output's RF count, centres, metrics or moments differ from output 0's.
    """
    first = sets[0]
    for o, rs in enumerate(sets[1:], start=1):
        for name in SHARED_ARRAYS:
            a, b = getattr(first, name)[: first.K], getattr(rs, name)[: rs.K]
            if rs.K != first.K or not np.array_equal(a, b):
                raise ValueError(f"shared_rfs: output {o}'s {name} differs from output 0's")
    reserve_shared(sets, first.C.shape[0])


def reserve_shared(sets: list[RFSet], cap: int) -> None:
    """:meth:`RFSet.reserve` of RF sets that share ``C, MM, CC`` (:func:`share_moments`)."""
    own = tuple(name for name in RFSet.ARRAYS if name not in SHARED_ARRAYS)
    for rs in sets[1:]:
        rs.reserve(cap, own)
    sets[0].reserve(cap)
    _alias_shared(sets)


def _alias_shared(sets: list[RFSet]) -> None:
    """Point every output's ``C, MM, CC`` at output 0's arrays."""
    for rs in sets[1:]:
        for name in SHARED_ARRAYS:
            setattr(rs, name, getattr(sets[0], name))


def stream_one(
    rs: RFSet,
    data: tuple[np.ndarray, np.ndarray, np.ndarray],
    P: np.ndarray,
    M0: np.ndarray,
    blocked: np.ndarray,
) -> None:
    """Streaming training of one output's RFs on plain arrays (``data[2]`` Y (n,)).

    :func:`~dmp_lwppr.lwppr._kernels_update.partial_fit_rows` called directly: the
    arithmetic of :meth:`RFLists.stream` for one output (the same bits) without its typed
    lists, whose dispatch cost more than the kernel's work on one 2-D row
    (``docs/decisions.md`` LWPPR 5u). Only for the RF moments ``CC`` (d_u, d_u) per RF
    (:func:`moments_kernel`).
    """
    Xn, Un, Y = data
    n = Xn.shape[0]
    i = 0
    while True:
        i, K = kr.partial_fit_rows(
            Xn, Un, Y, i, rs.K, rs.C, rs.MM, rs.V, rs.S, rs.CC, P, M0, blocked
        )
        rs.K = int(K)
        if i >= n:
            return
        rs.reserve(rs.K + 1)


def moments_kernel(sets: list[RFSet], du: int) -> bool:
    """Whether :func:`stream_one` serves ``sets``: one output whose RFs keep their moments
    ``CC`` (cap, d_u, d_u) (another local model keeps other arrays: :meth:`RFLists.stream`).
    """
    return len(sets) == 1 and sets[0].CC.shape[1:] == (du, du)


class RFLists:
    """The RF arrays of all outputs as numba typed lists, for the kernels of all outputs.

    Built from the outputs' :class:`RFSet` s and valid while none of them has grown
    (:meth:`RFSet.reserve` replaces the arrays): :meth:`current` rebuilds it then. ``K``
    (n_out,) int64 is refreshed from the sets by :meth:`counts` before each call and
    written back by :meth:`store_counts` after it.
    """

    __slots__ = ("src", "C", "MM", "V", "S", "CC", "PL", "K", "shared")

    def __init__(self, sets: list[RFSet]) -> None:
        from numba.typed import List

        def typed(name: str) -> Any:
            lst = List()
            for rs in sets:
                lst.append(getattr(rs, name))
            return lst

        self.src = [rs.C for rs in sets]
        self.C, self.MM, self.V, self.S, self.CC, self.PL = (typed(name) for name in RFSet.ARRAYS)
        self.K = np.zeros(len(sets), dtype=np.int64)
        first = sets[0]
        self.shared = len(sets) > 1 and all(
            getattr(rs, name) is getattr(first, name) for rs in sets for name in SHARED_ARRAYS
        )

    @staticmethod
    def current(lists: RFLists | None, sets: list[RFSet]) -> RFLists:
        """``lists`` if it still holds the arrays of ``sets``, else a new one."""
        if lists is None or len(lists.src) != len(sets):
            return RFLists(sets)
        for c, rs in zip(lists.src, sets, strict=True):
            if c is not rs.C:
                return RFLists(sets)
        return lists

    def counts(self, sets: list[RFSet]) -> np.ndarray:
        """``K`` set to the sets' RF counts."""
        for o, rs in enumerate(sets):
            self.K[o] = rs.K
        return self.K

    def store_counts(self, sets: list[RFSet]) -> None:
        """The kernels' RF counts back into the sets."""
        for o, rs in enumerate(sets):
            rs.K = int(self.K[o])

    def stream(
        self,
        sets: list[RFSet],
        data: tuple[np.ndarray, np.ndarray, np.ndarray],
        P: np.ndarray,
        M0: np.ndarray,
        blocked: np.ndarray,
    ) -> RFLists:
        """Streaming training of every output in one kernel call (``data[2]`` (n_out, n)).

        Returns the lists valid afterwards (new ones if a set had to grow).
        """
        Xn, Un, Yt = data
        lists, o, i = self, 0, 0
        while True:
            K = lists.counts(sets)
            if P[kr.P_LOCAL] > 0.5:
                o, i = kr.ipls_fit_outputs(
                    Xn, Un, Yt, o, i, K, lists.C, lists.MM, lists.V, lists.S, lists.PL,
                    P, M0, blocked, lists.shared,
                )  # fmt: skip
            else:
                o, i = kr.partial_fit_outputs(
                    Xn, Un, Yt, o, i, K, lists.C, lists.MM, lists.V, lists.S, lists.CC,
                    P, M0, blocked, lists.shared,
                )  # fmt: skip
            lists.store_counts(sets)
            if o >= len(sets):
                return lists
            if lists.shared:
                reserve_shared(sets, sets[0].K + 1)
            else:
                sets[o].reserve(sets[o].K + 1)
            lists = RFLists(sets)


class PredictCache:
    """The trusted RFs of all outputs in the compact form of the prediction kernel.

    Built by :func:`predict_sets` from the RF sets and dropped by every change
    of them (``fit``, ``partial_fit``, loading), so a prediction only reads it. Arrays as
    documented at :func:`dmp_lwppr.lwppr._kernels.gather_trusted`: ``offs`` (n_out + 1,)
    row offsets of the outputs, ``lead`` (n_out,) the output whose activations each output
    shares (:func:`~dmp_lwppr.lwppr._kernels.share_kernels`).
    """

    __slots__ = ("offs", "lead", "KX", "MT", "KU", "KS")

    def __init__(self, sets: list[RFSet], P: np.ndarray, dx: int, du: int) -> None:
        nk = sum(rs.K for rs in sets)
        full = P[kr.P_DIAG_ONLY] <= 0.5
        self.KX = np.empty((nk, 2, dx))
        self.MT = np.empty((nk if full else 0, dx, dx))
        self.KU = np.empty((nk, 3, du))
        self.KS = np.empty((nk, 3))
        offs = np.zeros(len(sets) + 1, dtype=np.int64)
        for o, rs in enumerate(sets):
            c = kr.gather_trusted(
                rs.K, rs.C, rs.MM, rs.V, rs.S, P, int(offs[o]), self.KX, self.MT, self.KU, self.KS
            )
            offs[o + 1] = offs[o] + c
        self.offs = offs
        self.lead = np.empty(len(sets), dtype=np.int64)
        kr.share_kernels(
            self.KX.reshape(nk, 2 * dx).view(np.int64),
            self.MT.reshape(self.MT.shape[0], dx * dx).view(np.int64),
            offs,
            self.lead,
        )


def local_models(
    rs: RFSet,
    P: np.ndarray,
    norms: tuple[np.ndarray, np.ndarray, float],
    intercept: bool,
) -> LocalModels:
    """The trusted RFs (``n_data > min_data``) of one output in raw units.

    ``norms = (norm_in (d_x,), norm_u (d_u,), norm_out of this output)``.
    """
    K = rs.K
    keep = np.flatnonzero(rs.S[:K, kr.S_NDATA] > P[kr.P_MIN_DATA])
    ni, nu, no = norms
    M = rs.MM[keep, kr.MM_M]
    Dn = np.einsum("kri,krj->kij", M, M)
    D = Dn / ni[None, :, None] / ni[None, None, :]
    beta = rs.V[keep, kr.V_BETA] * no / nu[None, :]
    if intercept:
        b0 = rs.S[keep, kr.S_B0] * no
        um = rs.V[keep, kr.V_UMEAN] * nu[None, :]
    else:
        b0 = np.zeros(len(keep))
        um = np.zeros((len(keep), rs.V.shape[2]))
    return LocalModels(
        centers=rs.C[keep, 0] * ni[None, :],
        D=D,
        beta=beta,
        b0=b0,
        u_mean=um,
        n_data=rs.S[keep, kr.S_NDATA].copy(),
        w_cutoff=float(P[kr.P_W_CUTOFF]),
    )


def predict_sets(
    X: np.ndarray,
    U: np.ndarray,
    sets: list[RFSet],
    cache: PredictCache | None,
    P: np.ndarray,
    norms: tuple[np.ndarray, np.ndarray, np.ndarray],
    want_std: bool,
    lists: RFLists | None = None,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Eq. (8) (and P1 if ``want_std``) for raw inputs X (n, d_x), U (n, d_u).

    From the RF arrays directly when ``cache`` is None (the first prediction after a
    change: building the compact copy would cost more; one kernel call over the outputs,
    on ``lists`` when they hold the arrays of ``sets``, on the plain arrays for one
    output), else from the compact copy (the same arithmetic in the same order, so the
    same bits). ``norms = (norm_in, norm_u, norm_out)``. Returns ``(y (n, n_out), std (n, n_out) or (0, 0), ok)``, ``ok`` False
    if X or U holds a non-finite value.
    """
    norm_in, norm_u, norm_out = norms
    n = X.shape[0]
    out = np.empty((n, len(sets)))
    std = np.empty((n, len(sets)) if want_std else (0, 0))
    if cache is None and len(sets) == 1:  # one output: no typed lists (see stream_one)
        rs = sets[0]
        ok = kr.predict_direct(
            X, U, norm_in, norm_u, 0, norm_out[0], rs.K, rs.C, rs.MM, rs.V, rs.S, P, out,
            std, want_std,
        )  # fmt: skip
        return out, std, ok
    if cache is None:
        lists = RFLists.current(lists, sets)
        ok = kr.predict_direct_outputs(
            X, U, norm_in, norm_u, norm_out, lists.counts(sets), lists.C, lists.MM,
            lists.V, lists.S, P, out, std, want_std, lists.shared,
        )  # fmt: skip
        return out, std, ok
    ok = kr.predict_compact(
        X, U, norm_in, norm_u, norm_out, cache.offs, cache.lead, cache.KX, cache.MT,
        cache.KU, cache.KS, P, out, std, want_std,
    )  # fmt: skip
    return out, std, ok
