"""Prediction of sets of densities through linear and nonlinear dynamics.

For ``x⁺ = A x + B_u u + B_w w + B_d d`` with ``w ~ N(0, C_w)`` and ``d ∈ E(d̂, D)``
every member ``N(m, C)`` maps to ``N(A m + B_u u + B_d d, C⁺)``, so the predicted set
is again a set of Gaussians with a common covariance (:func:`predict_linear`).
Nonlinear dynamics ``x⁺ = a(x, u, w, d)`` are first fitted by one affine model over
the whole joint set of means and systematic errors, then predicted the same way, and
with ``inflate=True`` the bound of the linearization error is added
(:func:`predict`, :func:`predict_batch`; Hekler et al. 2010).

**Which path runs.** For a model with an SX form (every model built from SX
symbols, and MX models that expand) the *compiled CasADi path* runs by default:
one mapped CasADi function per batch (:mod:`.compiled`, built from the SX graphs
of :mod:`.symbolic` and evaluated through :mod:`.kernel_map`), because it does
the whole prediction of a batch in one C call, where the numpy path maps the
model, fits and sums in separate array operations (timings in
``benchmarks/bench_calls.py``). The *numpy reference path*
(:func:`.reference.predict_reference`) is the oracle: it states each equation
with arrays, runs for models without an SX form, and the compiled path is tested
against it to round-off (``tests/test_symbolic_prediction.py``).

The affine fit and the argument checks of the batches live in
:mod:`setnmpc.linearization`; the componentwise remainder bound in
:mod:`setnmpc.remainder`. The public functions check their arguments once and
call :func:`_predict_batch`, the kernel that trusts them (hot paths call it).
"""

from ._api import _check_set as _check_set
from ._api import _predict_batch as _predict_batch
from ._api import predict as predict
from ._api import predict_batch as predict_batch
from ._api import predict_linear as predict_linear
from .result import BatchPrediction as BatchPrediction

__all__ = ["BatchPrediction", "predict", "predict_batch", "predict_linear"]
