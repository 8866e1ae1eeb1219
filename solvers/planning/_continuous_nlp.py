r"""The NLP of :class:`solvers.planning.ContinuousPlanner`, built once and cached.

Decision variables: the inputs ``u_0, …, u_{N−1}`` in a box, one slack ``ξ_i ≥ 0``
for the safety constraint and one ``η_i ≥ 0`` for the heading cap of each predicted
set ``S_i`` (``i = 1..N``), and per wall member the auxiliary variables of the
separating-direction formulation.

Centres are symbolic; shapes, covariances and fit offsets are parameters frozen at
the last linearization (the zero-order scheme):

    c_{i+1} = a(c_i, u_i, 0, d̂) + o_i,      o_i = c̄_{i+1} − a(c̄_i, ū_i, 0, d̂),

with ``c̄, ū`` the linearization point, so the NLP's centres equal the true
predicted centres there. With ``p_i = Pos c_i`` and ``P_i`` the (frozen) shape of
the measured position ellipsoid (:meth:`WallFollowingReward.measured_ellipsoids`),
each wall member ``W`` gives a distance ``d_i`` and a robust constraint
``d_i + ξ_i ≥ s + margin``:

* half-plane ``{nᵀy ≤ b}``: ``d_i = nᵀp_i − b − σ_i``, ``σ_i = √(nᵀP_i n)`` (exact);
* line ``{nᵀy = b}``: the same with the side ``ς = sign(nᵀp̄_i − b)`` of the
  linearization point, ``d_i = ς(nᵀp_i − b) − σ_i``;
* segment or polygon with vertices ``v_j``: a direction ``a_i``, ``‖a_i‖² ≤ 1``, with
  ``a_iᵀv_j − a_iᵀp_i − √(a_iᵀP_i a_i + ε²) + ξ_i ≥ s + margin`` for every ``j``
  (the dual ``d = max_{‖a‖≤1} [min_{y∈W} aᵀy − aᵀp − √(aᵀPa)]``; ``ε`` makes the
  root differentiable and the constraint at most ``ε`` more conservative). The
  objective needs the distance itself, ``d² = min ‖p + L v − Σ_j λ_j v_j‖²`` over
  ``‖v‖ ≤ 1`` and the simplex ``λ`` (``P = L Lᵀ``); since the objective maximises
  ``−d²``, that inner minimum merges into the outer maximisation.

The objective maximised is the paper's reward with the constraint in place of the
penalty branch and ``|·|`` smoothed,

    Σ_{i=1}^{N} −[ Σ_W ω_{iW} d_{iW}² + α √((φ̂_i − φ_wall)² + ε²) ] − ρ Σ_i (ξ_i + η_i),

where ``ω_{iW} = 1`` for the wall member nearest at the linearization (a union of
walls scores its nearest member, every member is constrained) and the heading cap
is ``|φ̂_i − φ_wall| ≤ φ_max + η_i``. ``S_0`` does not depend on the inputs and is
left out.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, cast

import casadi as ca
import numpy as np

from formulations.geometry import HALFSPACE, HYPERPLANE, VERTICES, Wall
from formulations.planning import PlanningProblem
from formulations.polygon import planar_view
from formulations.rewards import WallFollowingReward
from setnmpc import Model
from setnmpc.errors import InvalidInputError
from setnmpc.model import Symbolic

from ._named_kernel import named

#: How many built NLPs one planner keeps (least recently used are dropped).
NLP_CACHE_SIZE = 8


def wall_members(reward: WallFollowingReward, name: str) -> tuple[Wall, ...]:
    """The convex members of the reward's wall; ``ValueError`` for an unsupported wall."""
    wall = reward.wall
    if not isinstance(wall, Wall):
        raise InvalidInputError(f"{name}.wall must be a formulations wall, got "
                                f"{type(wall).__name__}",
                                argument=name)
    k = len(reward.position_indices)
    for member in wall.members:
        if not closed_form(member) and member_vertices(member) is None:
            raise InvalidInputError(f"{name}.wall: ContinuousPlanner needs a wall member with a "
                                    "closed form (capability 'halfspace' or 'hyperplane') or "
                                    f"vertices; the {type(member).__name__} member has "
                                    f"{sorted(member.capabilities) or 'no capabilities'}",
                                    argument=name)
        if member.dim != k:
            raise InvalidInputError(f"{name}.wall has dimension {member.dim}, but the reward has "
                                    f"{k} position coordinates", argument=name)
    return wall.members


def closed_form(member: Wall) -> bool:
    """Whether the member is a half-space or hyperplane (``normal``, ``offset``).

    Parameters
    ----------
    member : Wall
        A convex wall.

    Returns
    -------
    bool
        It declares the capability ``"halfspace"`` or ``"hyperplane"``.
    """
    return bool({HALFSPACE, HYPERPLANE} & member.capabilities)


def member_vertices(member: Wall) -> np.ndarray | None:
    """The vertices whose convex hull is the member, or ``None``.

    Parameters
    ----------
    member : Wall
        A convex wall.

    Returns
    -------
    ndarray, shape (V, k), or None
        ``member.vertices`` for a wall with the capability ``"vertices"``; for a
        bounded 2-D wall given by inequalities, the vertices they enumerate.
    """
    if VERTICES in member.capabilities:
        return np.asarray(cast(Any, member).vertices, dtype=float)
    view = planar_view(member)
    return None if view is None else view.vertices


def _member_key(member: Wall) -> tuple:
    if closed_form(member):
        plane: Any = member  # a half-space or hyperplane: normal and offset
        return (type(member).__name__, tuple(np.asarray(plane.normal).tolist()),
                float(plane.offset))
    verts = cast(np.ndarray, member_vertices(member))  # wall_members admitted it
    return (type(member).__name__, verts.tobytes(), verts.shape)


def reward_key(reward: WallFollowingReward) -> tuple:
    """Everything of a reward the NLP's structure and constants depend on."""
    return (reward.safety_distance, reward.alpha, reward.position_indices,
            reward.heading_index, reward.wall_heading, reward.heading_cap,
            tuple(_member_key(m) for m in reward.wall.members))


@dataclass
class StageLayout:
    """Where a stage's wall data sits in the parameter vector."""

    reward: WallFollowingReward
    members: tuple[Wall, ...]
    param_slices: list[slice]


@dataclass
class BuiltNLP:
    """A compiled IPOPT solver and the layout of its variables and parameters."""

    solver: ca.Function
    n_vars: int
    n_inputs: int
    stages: list[StageLayout]
    var_slices: list[list[slice]]
    lbg: np.ndarray
    ubg: np.ndarray


class _Vars:
    """Allocates a flat decision (or parameter) vector piece by piece."""

    def __init__(self, sym: Any) -> None:
        self.parts: list[Symbolic] = []
        self.sym, self.size = sym, 0

    def add(self, name: str, n: int) -> tuple[Symbolic, slice]:
        part = self.sym.sym(name, n)
        self.parts.append(part)
        sl = slice(self.size, self.size + n)
        self.size += n
        return part, sl

    def vector(self) -> Symbolic:
        return ca.vertcat(*self.parts)


def expanded_dynamics(model: Model) -> tuple[ca.Function, Any]:
    """The model's dynamics ``(x, u, w, d) ↦ x_next``, named, SX where it expands,
    and the symbol type.

    An MX model that cannot be expanded keeps its MX function (and MX symbols).
    """
    dyn = model.dynamics_function
    sym: Any = ca.SX
    if not model.is_sx:
        try:
            dyn = dyn.expand()
        except RuntimeError:
            sym = ca.MX
    args = {name: sym.sym(name, size) for name, size in
            (("x", model.nx), ("u", model.nu), ("w", model.nw), ("d", model.nd))}
    # Model.dynamics_function takes (x, u, w, d) and returns x⁺ first (setnmpc.Model)
    x_next = dyn.call(list(args.values()))[0]
    return named("setnmpc_dynamics", args, {"x_next": x_next}), sym


def build_nlp(problem: PlanningProblem, smoothing: float, violation_weight: float,
              margin: float, options: dict, root_smoothing: float = 1e-4) -> BuiltNLP:
    """Build the NLP described in the module docstring for ``problem``.

    ``smoothing`` is the ``ε`` of the heading term's ``√(x² + ε²)`` (radians),
    ``root_smoothing`` that of the polygon constraint's ``√(aᵀPa + ε²)`` (wall units).
    """
    model = problem.model
    n, nu, horizon = model.nx, model.nu, problem.horizon
    dynamics, sym = expanded_dynamics(model)
    z, p = _Vars(sym), _Vars(sym)
    decisions = len(problem.block_lengths)
    u_all, _ = z.add("u", decisions * nu)  # one input per block (move blocking)
    block_of = np.repeat(np.arange(decisions), problem.block_lengths)
    xi, _ = z.add("xi", horizon)
    eta, _ = z.add("eta", horizon)
    c0, _ = p.add("c0", n)
    d_hat, _ = p.add("d_hat", model.nd)
    offsets, _ = p.add("offsets", horizon * n)
    eps2, root_eps2 = smoothing**2, root_smoothing**2
    lower_b: list[float] = []
    upper_b: list[float] = []
    g: list[Symbolic] = []

    def constrain(expr: Symbolic, lo: float, hi: float) -> None:
        g.append(expr)
        lower_b.extend([lo] * expr.numel())
        upper_b.extend([hi] * expr.numel())

    reward_sum: Symbolic = 0
    stages: list[StageLayout] = []
    var_slices: list[list[slice]] = []
    c = c0
    for i in range(horizon):
        u_i = u_all[int(block_of[i]) * nu:(int(block_of[i]) + 1) * nu]
        c = dynamics(x=c, u=u_i, w=ca.DM.zeros(model.nw), d=d_hat)["x_next"] \
            + offsets[i * n:(i + 1) * n]
        # build_nlp serves wall-following rewards only; S_{i+1} against the walls at
        # the plant's time + i + 1 (moving walls; the rewards themselves otherwise)
        reward = cast(WallFollowingReward, problem.terminal_at() if i == horizon - 1
                      else problem.stage_reward_at(i + 1))
        members = reward.wall.members
        pos = ca.vertcat(*[c[j] for j in reward.position_indices])
        k = len(reward.position_indices)
        s_min = float(reward.safety_distance) + margin
        slices, vslices = [], []
        for j, member in enumerate(members):
            weight, _ = p.add(f"w_{i}_{j}", 1)
            if closed_form(member):
                data, sl = p.add(f"sig_{i}_{j}", 2)  # (σ, side)
                side = 1.0 if HALFSPACE in member.capabilities else data[1]
                normal = ca.DM(np.asarray(cast(Any, member).normal, dtype=float))
                dist = side * (ca.dot(normal, pos) - float(cast(Any, member).offset)) - data[0]
                constrain(dist + xi[i], s_min, ca.inf)
                reward_sum -= weight * dist**2
                vslices.append(slice(0, 0))
            else:
                verts = cast(np.ndarray, member_vertices(member))
                data, sl = p.add(f"L_{i}_{j}", k * k)
                chol = ca.reshape(data, k, k)
                a, sa = z.add(f"a_{i}_{j}", k)
                v, _ = z.add(f"v_{i}_{j}", k)
                lam, sl_lam = z.add(f"lam_{i}_{j}", len(verts))
                root = ca.sqrt(ca.sumsqr(ca.mtimes(chol.T, a)) + root_eps2)
                gaps = ca.mtimes(ca.DM(verts), a) - ca.dot(a, pos) - root
                constrain(gaps + xi[i], s_min, ca.inf)
                constrain(ca.sumsqr(a), -ca.inf, 1.0)
                constrain(ca.sumsqr(v), -ca.inf, 1.0)
                constrain(ca.sum1(lam), 1.0, 1.0)
                gap = pos + ca.mtimes(chol, v) - ca.mtimes(ca.DM(verts.T), lam)
                reward_sum -= weight * ca.sumsqr(gap)
                vslices.append(slice(sa.start, sl_lam.stop))
            slices.append(slice(sl.start - 1, sl.stop))  # weight, then the data
        if reward.heading_index is not None:
            dev = c[reward.heading_index] - reward.wall_heading
            reward_sum -= reward.alpha * ca.sqrt(dev**2 + eps2)
            if reward.heading_cap is not None:
                constrain(dev - eta[i], -ca.inf, float(reward.heading_cap))
                constrain(dev + eta[i], -float(reward.heading_cap), ca.inf)
        stages.append(StageLayout(reward, members, slices))
        var_slices.append(vslices)
    scale = max(max(float(cast(WallFollowingReward, r).safety_distance) ** 2 for r in
                    (problem.stage_reward, problem.terminal)), 1e-8) * horizon
    slack: Symbolic = ca.sum1(xi) + ca.sum1(eta)
    objective = -(reward_sum - violation_weight * slack) / scale
    nlp = {"x": z.vector(), "p": p.vector(), "f": objective, "g": ca.vertcat(*g)}
    solver = ca.nlpsol("solver", "ipopt", nlp, options)
    return BuiltNLP(solver, z.size, decisions * nu, stages, var_slices,
                    np.array(lower_b), np.array(upper_b))


class NLPCache:
    """Built NLPs keyed by problem structure and horizon (LRU, :data:`NLP_CACHE_SIZE`)."""

    def __init__(self) -> None:
        self._items: OrderedDict[tuple, tuple[object, BuiltNLP]] = OrderedDict()

    @staticmethod
    def key(problem: PlanningProblem) -> tuple:
        """The structure the NLP depends on (the model is compared by identity)."""
        key = (id(problem.model.dynamics_function), problem.horizon, problem.block_lengths,
               problem.model.nu, reward_key(cast(WallFollowingReward, problem.stage_reward)),
               reward_key(cast(WallFollowingReward, problem.terminal)))
        if not problem.time_varying:
            return key
        # moving walls are constants of the NLP: one NLP per start time
        stages = [problem.stage_reward_at(i + 1) for i in range(problem.horizon - 1)]
        stages.append(problem.terminal_at())
        return (*key, tuple(reward_key(cast(WallFollowingReward, r)) for r in stages))

    def get(self, problem: PlanningProblem, build: object) -> tuple[BuiltNLP, bool]:
        """The cached NLP for ``problem`` (``build(problem)`` on a miss) and whether it hit."""
        key = self.key(problem)
        item = self._items.get(key)
        if item is not None and item[0] is problem.model.dynamics_function:
            self._items.move_to_end(key)
            return item[1], True
        built = build(problem)  # type: ignore[operator]
        self._items[key] = (problem.model.dynamics_function, built)
        if len(self._items) > NLP_CACHE_SIZE:
            self._items.popitem(last=False)
        return built, False


def stage_parameters(stage: StageLayout, pos_c: np.ndarray, pos_x: np.ndarray,
                     member_distances: np.ndarray) -> np.ndarray:
    """Parameter values of one stage's wall members at the linearization point.

    ``pos_c (k,)`` and ``pos_x (k, k)`` are the measured position ellipsoid;
    ``member_distances`` the distance to each member (the nearest gets weight 1).
    """
    out = []
    nearest = int(np.argmin(member_distances))
    for j, member in enumerate(stage.members):
        weight = 1.0 if j == nearest else 0.0
        if closed_form(member):
            plane: Any = member  # a half-space or hyperplane: normal and offset
            normal = np.asarray(plane.normal, dtype=float)
            sigma = float(np.sqrt(max(normal @ pos_x @ normal, 0.0)))
            side = 1.0 if normal @ pos_c - float(plane.offset) >= 0 else -1.0
            out.append([weight, sigma, side])
        else:
            val, vec = np.linalg.eigh(0.5 * (pos_x + pos_x.T))
            chol = vec * np.sqrt(np.clip(val, 0.0, None))
            out.append([weight, *chol.ravel(order="F")])
    return np.concatenate([np.asarray(o, dtype=float) for o in out])


def auxiliary_guess(stage: StageLayout, pos_c: np.ndarray, pos_x: np.ndarray) -> list[np.ndarray]:
    """Starting values of each vertex member's ``(a, v, λ)``; empty for closed forms.

    ``a`` points from the centre to its nearest wall point ``y``, ``v`` gives the
    support point ``c + P a/√(aᵀPa)`` of the ellipsoid in that direction and ``λ``
    writes ``y`` as a convex combination of the vertices (non-negative least squares).
    """
    from scipy.optimize import nnls

    out = []
    val, vec = np.linalg.eigh(0.5 * (pos_x + pos_x.T))
    chol = vec * np.sqrt(np.clip(val, 0.0, None))
    for member in stage.members:
        if closed_form(member):
            out.append(np.zeros(0))
            continue
        verts = cast(np.ndarray, member_vertices(member))
        nearest = member.project(pos_c)
        toward = nearest - pos_c
        norm = float(np.linalg.norm(toward))
        a = toward / norm if norm > 0 else np.eye(pos_c.size)[0]
        la = chol.T @ a
        v = la / np.linalg.norm(la) if np.linalg.norm(la) > 0 else np.zeros(pos_c.size)
        lam, _ = nnls(np.vstack([verts.T, np.ones(len(verts))]), np.append(nearest, 1.0))
        out.append(np.concatenate([a, v, lam / max(lam.sum(), 1e-300)]))
    return out
