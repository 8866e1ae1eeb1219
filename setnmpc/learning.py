"""Learned constants: the two-stage bias filter on a structured mean set.

A constant error ``p = p₀ + Π θ`` (``θ`` in the unit box of a :class:`~setnmpc.Box`
bound or the unit ball of an ellipsoidal one) is carried by the structured filter as
the columns ``T_θ`` of the mean set (Friedland's *sensitivity*: every member's mean is
the bias-free estimate plus ``T_θ θ``; Friedland [1]_). With ``Constant(..., learn=True)``
it is also *learned*, as in the two-stage estimator (Friedland [1]_, Ignagni [2]_):

- every update's innovation of the member with the true ``θ`` is
  ``ν_k = S_k θ + e_k + n_k`` with the sensitivity ``S_k = H_k T_θ``, the bounded
  part ``e_k = H_k (G_o ξ + Σ_j L_j v_j) + ε_k + b_k`` (the other generators and
  terms: steering bias, remainder boxes, prior, measurement bias ``b_k``, fit
  remainder ``ε_k``) and ``n_k ~ N(0, Σ_k)``, ``Σ_k = H_k C_k H_kᵀ + R``, white
  for the Kalman gain; for any other gain they are correlated and the recursion
  :func:`moments_update` keeps ``Q_k = Cov(g_k)`` exact (``Q_k = M_k`` for the
  Kalman gain);
- the filter accumulates the information ``M_k = Σ_i S_iᵀ Σ_i⁻¹ S_i`` and
  ``y_k = Σ_i S_iᵀ Σ_i⁻¹ ν_i`` *inside the mean set*, as ``r`` accumulator rows
  after ``z`` (the update maps every generator and term by
  ``[[I − K H, 0], [J H, I]]`` with ``J = S_kᵀ Σ_k⁻¹`` and adds ``[K; −J] R_s^{1/2}``
  and ``[K; −J] r_i e_i``): the accumulator rows of the ``θ`` columns are ``M_k``,
  those of every other column ``A`` its image in ``y``, the centre's ``−y_k``. So
  ``y_k = M_k θ + Σ A ζ + g_k`` with ``g_k ~ N(0, Q_k)`` and ``ζ`` the other
  columns' unit coordinates, exactly (for a linear model), folding included (a
  fold is an outer bound of the joint rows);
- :func:`learned_view` solves for ``θ`` along the eigenvectors ``u_i`` of
  ``M_k = U Λ Uᵀ`` that the data see better than the prior (``O``, below):
  ``P_O θ = W (y − Σ A ζ − g)``, ``W = U_O Λ_O⁻¹ U_Oᵀ``, and ``W g ~ N(0, W Q W)``
  lies in ``{(W Q W)^{1/2} s : ‖s‖ ≤ χ}`` with probability ``F_{χ²_{|O|}}(χ²)``;
  the other directions keep the prior:
  ``P_⊥ θ ∈ P_⊥ Θ`` (``θ = P_O θ + P_⊥ θ``). Substituting into every member,

      c' = c + T W y,   Z' = Z − T W A (every other generator and term),
      new term χ T (W Q W)^{1/2},   T P_⊥ (the prior, box columns and ball blocks),

  the *learned mean set*: the bias-free part plus the sensitivity times the learned
  set of ``θ``, the bounded errors carried exactly as Minkowski terms (correlated
  with the state through the same ``ζ``).

``O`` is chosen among the ``u_i`` with ``λ_i > 0`` whose learned extent
``λ_i⁻¹ (χ_r √(u_iᵀ Q u_i) + Σ |u_iᵀ A_gen| + Σ ‖u_iᵀ A_term‖)`` is below the
prior's ``h_Θ(u_i)`` (``Q = Cov(g)``): in the order of that ratio, the prefix (the
empty one — the carried set — included) whose set has the smallest bounding box on
``x`` (log-volume), made at each update and kept until the next. The choice
depends on ``M``, ``Q`` and ``A`` only (not on the data, for a linear model), so the
χ² statement holds, and at an update the reported set is never wider (in that
measure) than the carried one. Directions with ``λ_i = 0`` (unobservable) keep
``P``'s bound exactly: their support is ``h_Θ``. The set is an outer bound of
``Θ ∩ {θ : ‖Λ_O^{-1/2} U_Oᵀ (M θ + Σ A ζ − y)‖ ≤ χ}`` (the ellipsoid is cut by the
prior along the directions it does not improve; the slab cuts along the others are
not taken: cutting the weakly seen directions by ``Θ`` and the learned slabs, by the
weak-duality bound ``u_iᵀθ ≤ h_Θ(u_i − U_O μ) + μᵀĉ + |μ|ᵀw``, was tried and changed
no width on ``landmark-bias`` or the linear test system, so it was left out).

**What "sound" means.** For a linear-Gaussian model, the true ``θ`` and the true
member's mean (the one the truth's density is centred on) lie in the learned set
at update ``k`` with probability at least ``1 − α_k`` (the event ``‖(WQW)^{-1/2}
W g_k‖ ≤ χ``): ``α_k = α`` per step (``confidence_over="step"``),
or ``α_k = 6 α / (π² k²)`` so that it lies in it at *every* step of the run with
probability ``≥ 1 − Σ_k α_k = 1 − α`` (``"run"``, a union bound). Between
updates the information does not change and the set is mapped exactly. For a
nonlinear model the statement holds for the linearized model (the fit's remainder
boxes are carried as bounded errors). A noise-free plant (``g = 0``) is inside at
every level.

**Drift is not learned** (decided). A drift moves by up to ``L · rate`` over ``L``
steps, so an estimate from a window of ``L`` updates of information ``i`` each is
worth ``χ/√(i L) + L · rate``, best at ``L* = (χ² / (4 i rate²))^{1/3}``; it beats
the carried amplitude box ``h`` only when that sum is well below ``h``, and the
window's per-step bookkeeping (one accumulator per window, ``L*`` of them) costs
more than the rest of the filter. The carried set already refines the drift by
set membership (its increment terms and the amplitude clamp, as in
arXiv:1909.13473), so a drift keeps that.

**Measured** (``docs/learned_adversarial.py``, ``docs/learned_filter_only.py``,
``docs/learned_coverage.py``): on ``adversarial`` (a constant steering bias, no
other per-step error) the learned set is markedly narrower than the carried one;
on ``landmark-bias`` it is the carried one: the weakest direction of ``M`` (the
common shift of all landmarks, ``λ ≈ 0.07`` against ``≈ 280`` for the best after
300 steps) carries most of the y half-width, and with every other direction known
exactly the y half-width would still be ≈ 5.7–6.0 cm.

References
----------
.. [1] B. Friedland, "Treatment of bias in recursive filtering", IEEE Transactions on
   Automatic Control 14(4), 359–367, 1969.
.. [2] M. B. Ignagni, "An alternate derivation and extension of Friedland's two-stage
   Kalman estimator", IEEE Transactions on Automatic Control 26(3), 746–750, 1981.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from scipy.stats import chi2

from .ellipsotope import Ellipsotope

Over = Literal["run", "step"]

#: Eigenvalues of ``M`` below this fraction of the largest count as unobservable.
RELATIVE_RANK = 1e-9


@dataclass(frozen=True)
class Learned:
    """Where the learned coordinates ``θ`` live in a carried structured mean set."""

    start: int
    """The first accumulator row (``layout.size``)."""
    generators: np.ndarray
    """Generator columns of the learned box constants (the first part of ``θ``)."""
    terms: tuple[int, ...]
    """Persistent terms of the learned ellipsoidal constants (the rest of ``θ``)."""
    term_sizes: tuple[int, ...]

    @property
    def dim(self) -> int:
        """``r``, the number of learned coordinates."""
        return int(self.generators.size) + sum(self.term_sizes)


def theta_columns(ms: Ellipsotope, learned: Learned) -> np.ndarray:
    """``[G_θ, L_θ]``: every row of the ``θ`` columns, shape ``(total, r)``."""
    return np.hstack([ms.generators[:, learned.generators],
                      *(ms.terms[j] for j in learned.terms)])


def information_gain(H: np.ndarray, cov: np.ndarray, r_cov: np.ndarray,
                     theta: np.ndarray) -> np.ndarray:
    """``J = S_kᵀ Σ_k⁻¹`` with ``S_k = H T_θ`` and ``Σ_k = H C Hᵀ + R``.

    Parameters
    ----------
    H : numpy.ndarray, shape (k, size)
        The update's fit over ``z``.
    cov : numpy.ndarray, shape (size, size)
        ``C`` before the update.
    r_cov : numpy.ndarray, shape (k, k)
        ``R``.
    theta : numpy.ndarray, shape (size, r)
        The ``z`` rows of the ``θ`` columns.

    Returns
    -------
    numpy.ndarray, shape (r, k)
        ``J``; ``J ν_k`` is the update's share of ``y`` and ``J S_k`` of ``M``.
    """
    innovation = H @ cov @ H.T + r_cov
    return np.linalg.solve(0.5 * (innovation + innovation.T), H @ theta).T


def moments_update(noise: np.ndarray, cross: np.ndarray, cov: np.ndarray, H: np.ndarray,
                   K: np.ndarray, r_cov: np.ndarray, info: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """One update of ``Q = Cov(g)`` and ``Γ = Cov(ε, g)`` for any gain ``K``.

    With ``n_k = H ε_k + v_k``, ``g_k = g_{k−1} + J n_k`` and the posterior error
    ``ε' = (I − K H) ε − K v``:

        Q_k = Q_{k−1} + J Σ_k Jᵀ + J H Γ + (J H Γ)ᵀ,
        Γ'  = (I − K H)(Γ + C Hᵀ Jᵀ) − K R Jᵀ,

    and a prediction maps ``Γ`` by ``A`` (the process noise is independent of ``g``).

    Parameters
    ----------
    noise, cross : numpy.ndarray, shapes (r, r), (n, r)
        ``Q_{k−1}`` and ``Γ = Cov(ε_k, g_{k−1})`` (prior error).
    cov : numpy.ndarray, shape (n, n)
        ``C`` before the update.
    H : numpy.ndarray, shape (k, n)
        The fit's ``x`` columns.
    K : numpy.ndarray, shape (n, k)
        The gain's ``x`` rows.
    r_cov : numpy.ndarray, shape (k, k)
        ``R``.
    info : numpy.ndarray, shape (r, k)
        ``J``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(Q_k, Γ')``.
    """
    sigma = H @ cov @ H.T + r_cov
    jhg = info @ H @ cross
    noise = noise + info @ sigma @ info.T + jhg + jhg.T
    cross = (np.eye(cov.shape[0]) - K @ H) @ (cross + cov @ H.T @ info.T) - K @ r_cov @ info.T
    return 0.5 * (noise + noise.T), cross


@lru_cache(maxsize=4096)
def confidence_radius(confidence: float, over: Over, updates: int, df: int) -> float:
    """``χ`` with ``P(χ²_df ≤ χ²) = 1 − α_k`` (``α = 1 − confidence``).

    Parameters
    ----------
    confidence : float
        ``1 − α`` in ``(0, 1)``.
    over : {"run", "step"}
        ``α_k = α`` per step, or ``α_k = 6 α / (π² k²)`` (union bound over the run).
    updates : int
        ``k ≥ 1``, the updates accumulated.
    df : int
        Degrees of freedom ``≥ 1``.

    Returns
    -------
    float
        ``√χ²_df(1 − α_k)``.
    """
    alpha = 1.0 - confidence
    if over == "run":
        alpha = alpha * 6.0 / (np.pi ** 2 * max(updates, 1) ** 2)
    return float(np.sqrt(chi2.isf(alpha, df)))


def learned_view(ms: Ellipsotope, learned: Learned, noise: np.ndarray, confidence: float,
                 over: Over, updates: int, score_rows: np.ndarray,
                 choice: dict[int, int] | None = None) -> Ellipsotope:
    """The learned mean set over ``z`` (the module notes' substitution).

    Parameters
    ----------
    ms : Ellipsotope
        The carried set over ``z`` and the accumulator rows.
    learned : Learned
        Where ``θ`` lives.
    noise : numpy.ndarray, shape (r, r)
        ``Q_k = Cov(g_k)`` (``M_k`` with the Kalman gain).
    confidence, over : float, {"run", "step"}
        The level (:func:`confidence_radius`).
    updates : int
        Updates accumulated (``0``: nothing learned, the carried rows of ``z``).
    score_rows : numpy.ndarray
        The rows (of ``z``) whose bounding box's log-volume picks ``O``.
    choice : dict, optional
        The prefix length chosen after each number of updates: when ``updates`` is
        in it, that choice is reused (predictions between updates do not change what
        the data say; any prefix is sound), otherwise it is made and stored.

    Returns
    -------
    Ellipsotope
        Over ``z``: ``c + T W y``, the other generators and terms ``Z − T W A``, the
        prior ``T P_⊥`` in place of the ``θ`` columns and the Gaussian term
        ``T U_O χ Λ_O^{-1/2}`` last.
    """
    size, r = learned.start, learned.dim
    theta = theta_columns(ms, learned)
    info = 0.5 * (theta[size:] + theta[size:].T)
    if updates < 1 or not np.any(info):
        return ms._project(np.arange(size))
    lam, vec = np.linalg.eigh(info)
    lam = np.clip(lam, 0.0, None)
    gen_mask = np.ones(ms.generators.shape[1], dtype=bool)
    gen_mask[learned.generators] = False
    others_g = ms.generators[:, gen_mask]
    term_set = set(learned.terms)
    others_t = [t for j, t in enumerate(ms.terms) if j not in term_set]
    # the bounded part's extent along every eigenvector, in θ units (times λ_i)
    proj = vec.T
    bounded = np.abs(proj @ others_g[size:]).sum(axis=1)
    for t in others_t:
        bounded = bounded + np.linalg.norm(proj @ t[size:], axis=1)
    n_g = learned.generators.size
    prior = np.abs(vec[:n_g]).sum(axis=0)
    start = n_g
    for k in learned.term_sizes:
        prior = prior + np.linalg.norm(vec[start:start + k], axis=0)
        start += k
    chi_r = confidence_radius(confidence, over, updates, r)
    safe = np.where(lam > 0.0, lam, 1.0)
    spread = np.sqrt(np.clip(np.einsum("ri,rs,si->i", vec, noise, vec), 0.0, None))
    # eigenvalues at rounding level are directions the data do not see
    seen = lam > RELATIVE_RANK * max(float(lam[-1]), 0.0)
    ratio = np.where(seen, (chi_r * spread + bounded) / safe / np.maximum(prior, 1e-300),
                     np.inf)
    order = [int(i) for i in np.argsort(ratio) if ratio[i] < 1.0]
    carried = ms._project(np.arange(size))
    if choice is not None and updates in choice:
        count = min(choice[updates], len(order))
        if count == 0:
            return carried
        chosen = np.zeros(r, dtype=bool)
        chosen[order[:count]] = True
        return _substitute(ms, learned, theta, vec, lam, chosen, noise, gen_mask,
                           confidence_radius(confidence, over, updates, count))
    if not order:
        if choice is not None:
            choice[updates] = 0
        return carried
    # score every candidate on the scored rows only (the substitution is row-wise)
    rows = np.concatenate([score_rows, np.arange(size, ms.dim)])
    small = ms._project(rows)
    small_learned = Learned(score_rows.size, learned.generators, learned.terms,
                            learned.term_sizes)
    best_count, best_score = 0, _score(small, np.arange(score_rows.size))
    for count in range(1, len(order) + 1):
        chosen = np.zeros(r, dtype=bool)
        chosen[order[:count]] = True
        view = _substitute(small, small_learned, theta[rows], vec, lam, chosen, noise,
                           gen_mask, confidence_radius(confidence, over, updates, count))
        score = _score(view, np.arange(score_rows.size))
        if score < best_score:
            best_count, best_score = count, score
    if choice is not None:
        choice[updates] = best_count
    if best_count == 0:
        return carried
    chosen = np.zeros(r, dtype=bool)
    chosen[order[:best_count]] = True
    return _substitute(ms, learned, theta, vec, lam, chosen, noise, gen_mask,
                       confidence_radius(confidence, over, updates, best_count))


def _score(view: Ellipsotope, rows: np.ndarray) -> float:
    """``Σ_i log h_i`` over ``rows`` (the log-volume of the bounding box; unit-free)."""
    return float(np.sum(np.log(view.half_widths()[rows] + 1e-300)))


def _substitute(ms: Ellipsotope, learned: Learned, theta: np.ndarray, vec: np.ndarray,
                lam: np.ndarray, chosen: np.ndarray, noise: np.ndarray,
                gen_mask: np.ndarray, chi: float) -> Ellipsotope:
    """The substitution of the module notes for the eigen-directions ``chosen``."""
    size, r, n_g = learned.start, learned.dim, learned.generators.size
    term_set = set(learned.terms)
    u_o, l_o = vec[:, chosen], lam[chosen]
    w_mat = (u_o / l_o) @ u_o.T
    perp = np.eye(r) - u_o @ u_o.T
    t_z = theta[:size]
    gain = t_z @ w_mat                                 # T W, shape (size, r)
    center = ms.center[:size] + gain @ (-ms.center[size:])
    others_g = ms.generators[:, gen_mask]
    gens = ms.generators[:size].copy()
    gens[:, gen_mask] = others_g[:size] - gain @ others_g[size:]
    gens[:, learned.generators] = t_z @ perp[:, :n_g]
    terms, start = [], n_g
    blocks = dict(zip(learned.terms, learned.term_sizes, strict=True))
    for j, t in enumerate(ms.terms):
        if j in term_set:
            terms.append(t_z @ perp[:, start:start + blocks[j]])
            start += blocks[j]
        else:
            terms.append(t[:size] - gain @ t[size:])
    val, vecs = np.linalg.eigh(w_mat @ noise @ w_mat)     # Cov(W g) = W Q W
    root = vecs * np.sqrt(np.clip(val, 0.0, None))
    terms.append(t_z @ (root * chi))
    return Ellipsotope._new(center, gens, [t for t in terms if np.any(t)])
