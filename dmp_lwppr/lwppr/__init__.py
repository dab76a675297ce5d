"""LWPPR: locally weighted probabilistic projection regression (paper section 2).

:class:`LWPPR` is an incremental regressor: Gaussian receptive fields (eq. 1), each with
a local linear model fitted by probabilistic projections (eqs. 2-6) and a distance metric
learned on-line by gradient descent on a leave-one-out cost (eq. 7). Predictions are the
normalised weighted mean of the local models (eq. 8). The equations, with the choices
the paper leaves open, are in ``docs/formulation.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "LWPPR": ".regressor",
    "LocalModels": ".regressor",
    "metric_cost_and_gradient": ".regressor",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from .regressor import LWPPR, LocalModels, metric_cost_and_gradient
