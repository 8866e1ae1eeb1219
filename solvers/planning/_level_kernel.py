r"""One CasADi function per node step of the planner's tree, mapped over a level.

Generated from the problem's :class:`setnmpc.Model` and rewards — nothing in it
knows a scenario. For one node ``(S, u)`` with ``S = (E(c, X), C)`` the *predict*
function re-states :func:`setnmpc.predict_batch` symbolically:

1. the axis points ``ẑ + t sᵢ vᵢ`` of the joint ellipsoid ``E((c, d̂), blkdiag(X, D))``
   (``t = ±k/m``); the principal axes ``vᵢ`` and lengths ``sᵢ`` are inputs, computed
   once per parent set in numpy (:meth:`LevelKernel.factor`) and shared by its
   children — CasADi has no symbolic eigendecomposition;
2. the dynamics and their exact Jacobians at every point (``w = 0``);
3. the value-and-Jacobian least-squares fit of
   ``setnmpc.linearization.fit_affine`` (closed form in the axis coordinates,
   points on zero-length axes masked out);
4. ``C⁺ = A C Aᵀ + B_w C_w B_wᵀ`` and the trace-optimal outer sum
   ``X⁺ = A X Aᵀ ⊕ B_d D B_dᵀ`` (``inflate=True`` runs on the batched path);
5. the state rewards of the child, when they state themselves symbolically
   (:meth:`formulations.SetReward.symbolic`).

A scheduled measurement adds an *update* function (the fit of ``h`` over the
predicted set, the Kalman or combined gain, the Joseph form, ``⊕ K R_s Kᵀ``) after a
numpy factorization of the predicted shapes, as :func:`setnmpc.update_batch`.

Each function is compiled to C (:mod:`solvers.planning._kernel_cache`) and evaluated with
``Function.map`` over all nodes of a level. Problem constants (the bias set, the
noise covariance, the reward's wall) are part of the graph and so of the cache key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from formulations.planning import PlanningProblem
from formulations.reward_forms import symbolic_form
from setnmpc import GaussianSet
from setnmpc.cache import Cache
from setnmpc.errors import InvalidInputError
from setnmpc.prediction.kernel_map import factor
from setnmpc.prediction.symbolic import (
    NotSymbolic,
    measurement_sx,
    minkowski_trace,
    prediction_node,
    sandwich,
    symbolic_fit,
)

from ._kernel_cache import ready
from ._named_kernel import NamedKernel, named, prepared

#: How many built kernels are kept per process (least recently used are dropped).
KERNEL_CACHE_SIZE = 16


class KernelUnavailable(NotSymbolic):
    """The problem cannot be written as a kernel; ``reason`` says why."""


def _measurement(problem: PlanningProblem, name: str) -> ca.Function:
    """``x ↦ (h, H)``: measurement ``name`` and its Jacobian, inputs and outputs named."""
    try:
        fun = measurement_sx(problem.model, name)
    except NotSymbolic as err:
        raise KernelUnavailable(err.reason) from err
    x = ca.SX.sym("x", problem.model.nx)
    h, jac = fun.call([x])  # measurement_sx documents (h(x), ∂h/∂x), unnamed
    return named("setnmpc_measurement", {"x": x}, {"h": h, "H": jac})


@dataclass
class _Rewards:
    """Symbolic stage and terminal rewards, or why there are none."""

    stage: ca.SX | None
    terminal: ca.SX | None
    reason: str | None


def _rewards(problem: PlanningProblem, c: ca.SX, x: ca.SX, cov: ca.SX,
             t: ca.SX | None = None) -> _Rewards:
    """The symbolic rewards of a set, through ``symbolic_form`` (which refuses a form
    inherited past an overridden numeric one); ``t`` the plant's step, for rewards
    that change with time."""
    try:
        stage = symbolic_form(problem.stage_reward, c, x, cov, t)
        term = stage if problem.terminal is problem.stage_reward else \
            symbolic_form(problem.terminal, c, x, cov, t)
    except NotSymbolic as err:
        return _Rewards(None, None, err.reason)
    return _Rewards(stage, term, None)


def _time_symbol(problem: PlanningProblem) -> dict[str, ca.SX]:
    """``{"t": symbol}`` for a problem whose rewards change with time, else ``{}``.

    The plant's step is a row input of the kernel (not a constant), so one kernel
    serves every closed-loop step; a time-invariant problem's kernel has no such
    input and stays what it was.
    """
    return {"t": ca.SX.sym("t", 1)} if problem.time_varying else {}


#: Names of one node's inputs (:func:`_set_symbols`) and of the shared inputs.
SET_INPUTS = ("c", "X", "C", "V", "s")
SHARED_NAMES = ("d_hat", "D_axes", "D", "C_w")
#: Names of a kernel's outputs: the child's set, then (symbolic rewards only) its rewards.
SET_OUTPUTS = ("c_next", "X_next", "C_next")
REWARD_OUTPUTS = ("stage_reward", "terminal_reward")
#: Names of the outputs of :func:`setnmpc.prediction.symbolic.prediction_node`, in
#: the order its docstring states them (it leaves them unnamed).
NODE_OUTPUTS = ("c_next", "X_next", "C_next", "A", "B_d", "B_w", "residual")


def _set_symbols(n: int) -> tuple[ca.SX, ...]:
    """Flat inputs of one node: ``c, vec X, vec C, vec V`` (columns ``vᵢ``), ``s``."""
    return (ca.SX.sym("c", n), ca.SX.sym("X", n * n), ca.SX.sym("C", n * n),
            ca.SX.sym("V", n * n), ca.SX.sym("s", n))


def _outputs(c: ca.SX, x: ca.SX, cov: ca.SX, rewards: _Rewards) -> dict[str, ca.SX]:
    outs = dict(zip(SET_OUTPUTS, (c, ca.vec(x), ca.vec(cov)), strict=True))
    if rewards.stage is not None and rewards.terminal is not None:  # reason is None
        outs.update(zip(REWARD_OUTPUTS, (rewards.stage, rewards.terminal), strict=True))
    return outs


def _node(problem: PlanningProblem) -> tuple[ca.Function, str | None]:
    """One child ``(S, u) → S⁺`` (and its rewards), the input ``u`` an input, named.

    Inputs ``c, X, C, V, s, sd`` of the parent, ``u``, and the shared ``d_hat,
    D_axes, D, C_w`` (:data:`SHARED_NAMES`); outputs :data:`SET_OUTPUTS` and, with
    symbolic rewards, :data:`REWARD_OUTPUTS`. Also returns why rewards are missing.
    """
    model = problem.model
    n, nd, nw = model.nx, model.nd, model.nw
    try:
        prediction = prediction_node(model, problem.points_per_axis,
                                     float(problem.jacobian_weight))
    except NotSymbolic as err:
        raise KernelUnavailable(err.reason) from err
    # prediction_node's inputs in its documented order, named here
    ins = dict(zip(SET_INPUTS, _set_symbols(n), strict=True))
    ins.update(sd=ca.SX.sym("sd", nd))
    clock = _time_symbol(problem)
    ins.update(clock)
    ins.update(u=ca.SX.sym("u", model.nu))
    # The bias set and the noise covariance are shared inputs (not graph constants):
    # an estimator may move the bias bound every step without a new kernel.
    shared = dict(d_hat=ca.SX.sym("d_hat", nd), D_axes=ca.SX.sym("D_axes", nd * nd),
                  D=ca.SX.sym("D", nd * nd), C_w=ca.SX.sym("C_w", nw * nw))
    ordered = [*(ins[k] for k in (*SET_INPUTS, "sd")), *shared.values(), ins["u"]]
    pred = dict(zip(NODE_OUTPUTS, prediction.call(ordered), strict=True))
    ins.update(shared)  # the shared inputs last, as NamedKernel maps them
    shape_next = ca.reshape(pred["X_next"], n, n)
    cov_next = ca.reshape(pred["C_next"], n, n)
    rewards = _rewards(problem, pred["c_next"], shape_next, cov_next, clock.get("t"))
    return (named("setnmpc_node", ins, _outputs(pred["c_next"], shape_next, cov_next, rewards)),
            rewards.reason)


def predict_function(problem: PlanningProblem) -> tuple[ca.Function, str | None]:
    """All ``K`` children of one node (module docstring) and why rewards are missing.

    Named inputs ``c, X, C, V, s, sd`` of the parent, then the shared ``d_hat,
    D_axes, D, C_w`` (:data:`SHARED_NAMES`); named outputs :data:`SET_OUTPUTS`, the
    children's ``c, vec X, vec C`` stacked child by child (``K·n``, ``K·n²``,
    ``K·n²``) and, with symbolic rewards, :data:`REWARD_OUTPUTS` (``K`` each). The
    inputs of ``problem.inputs`` are constants of the graph.
    """
    node, reason = _node(problem)
    args = {name: ca.SX.sym(name, node.numel_in(name)) for name in node.name_in()
            if name != "u"}
    # One child per input: the node graph inlined with the input as a constant.
    children = [node.call({**args, "u": ca.DM(row)})
                for row in np.asarray(problem.inputs, dtype=float)]
    outs = {name: ca.vertcat(*[child[name] for child in children]) for name in node.name_out()}
    return named("setnmpc_children", args, outs), reason


def update_function(problem: PlanningProblem, index: int) -> ca.Function:
    """The update of one node by ``problem.measurements[index]`` (``z`` not needed)."""
    meas = problem.measurements[index]
    model = problem.model
    n = model.nx
    h = _measurement(problem, meas.name)
    k = model.measurement_dim(meas.name)
    c, xf, cf, vf, sx = _set_symbols(n)
    x_mat, cov, vec = ca.reshape(xf, n, n), ca.reshape(cf, n, n), ca.reshape(vf, n, n)

    def evaluate(z: ca.SX) -> tuple[ca.SX, ca.SX]:
        out = h(x=z)
        return out["h"], out["H"]

    _, h_mat, _ = symbolic_fit(evaluate, c, [vec[:, i] for i in range(n)], sx,
                               problem.points_per_axis, float(problem.jacobian_weight), k)
    r_cov = ca.DM(np.asarray(meas.noise_cov, dtype=float).reshape(k, k))
    r_bias = None if meas.bias_shape is None else \
        ca.DM(np.asarray(meas.bias_shape, dtype=float).reshape(k, k))
    lam = float(problem.gain_weight)
    if problem.gain == "kalman":
        prior, innov_r = cov, r_cov
    else:
        prior, innov_r = cov + lam * x_mat, r_cov if r_bias is None else r_cov + lam * r_bias
    innovation = sandwich(h_mat, prior) + innov_r
    gain = ca.solve(innovation, ca.mtimes(h_mat, prior)).T
    ikh = ca.DM.eye(n) - ca.mtimes(gain, h_mat)
    cov_post = sandwich(ikh, cov) + sandwich(gain, r_cov)
    shape_post = sandwich(ikh, x_mat)
    if r_bias is not None:
        shape_post = minkowski_trace(shape_post, sandwich(gain, r_bias))
    clock = _time_symbol(problem)
    rewards = _rewards(problem, c, shape_post, cov_post, clock.get("t"))
    ins = dict(zip(SET_INPUTS, (c, xf, cf, vf, sx), strict=True))
    ins.update(clock)
    return named(f"setnmpc_update{index}", ins, _outputs(c, shape_post, cov_post, rewards))


class KernelInputs(NamedTuple):
    """What a kernel needs of one problem besides its structure (:meth:`LevelKernel.bind`)."""

    bias_eigenvalues: np.ndarray
    shared: dict[str, np.ndarray]
    #: The plant's step of the problem's ``S_0`` (``PlanningProblem.time``).
    time: int = 0


class LevelKernel:
    """The compiled (or interpreted) node step of a problem, mapped over batches.

    Attributes
    ----------
    path : {"compiled", "interpreted"}
        Which one runs.
    compile_reason : str or None
        Why the interpreted function runs.
    reward_reason : str or None
        Why the rewards are not in the kernel (the planner then scores the sets
        with the batched numpy rewards); ``None`` when they are.
    """

    def __init__(self, problem: PlanningProblem, compile: bool | str = True) -> None:
        self.n = problem.model.nx
        self.k = len(input_set(problem))
        self.timed = problem.time_varying
        pred, self.reward_reason = predict_function(problem)
        updates = [update_function(problem, i) for i in range(len(problem.measurements))]
        self._pending: dict[str, tuple[ca.Function, tuple[str, ...]]] = {}
        self._paths: dict[str, str] = {}
        self._reasons: dict[str, str | None] = {}
        built = [self._prepare(f"update{index - 1}" if index else "predict", fun, compile,
                               SHARED_NAMES if index == 0 else ())
                 for index, fun in enumerate([pred, *updates])]
        self._predict, self._updates = built[0][0], [k for k, _, _ in built[1:]]
        self._steps = [meas.step for meas in problem.measurements]
        self._problem, self._compile = problem, compile
        self._held: NamedKernel | None = None
        self._reward: NamedKernel | None = None
        if self.has_rewards:
            c, xf, cf, _, _ = _set_symbols(self.n)
            clock = _time_symbol(problem)
            r = symbolic_form(problem.stage_reward, c, ca.reshape(xf, self.n, self.n),
                              ca.reshape(cf, self.n, self.n), clock.get("t"))
            self._reward = NamedKernel(named("setnmpc_reward",
                                             {"c": c, "X": xf, "C": cf, **clock},
                                             {"stage_reward": r}))

    @property
    def path(self) -> str:
        """``"compiled"`` when every function runs compiled, else ``"interpreted"``."""
        return "compiled" if all(p == "compiled" for p in self._paths.values()) \
            else "interpreted"

    @property
    def compile_reason(self) -> str | None:
        """Why a function runs interpreted (the first reason), or ``None``."""
        return next((r for r in self._reasons.values() if r is not None), None)

    def _prepare(self, role: str, fun: ca.Function, compile: bool | str,
                 shared: tuple[str, ...]) -> tuple[NamedKernel, str, str | None]:
        """``fun`` compiled or interpreted and mapped; a build still running is remembered
        under ``role`` and swapped in by :meth:`refresh`."""
        kernel, path, reason = prepared(fun, compile, shared)
        self._paths[role], self._reasons[role] = path, reason
        if compile and path == "interpreted" and reason is not None \
                and "in the background" in reason:
            self._pending[role] = (fun, shared)
        return kernel, path, reason

    def refresh(self) -> None:
        """Swap in every function whose background build has finished (between plans)."""
        for role, (fun, shared) in list(self._pending.items()):
            loaded = ready(fun)
            if loaded is None:
                continue
            kernel = NamedKernel(loaded, shared)
            if role == "predict":
                self._predict = kernel
            elif role == "held":
                self._held = kernel
            else:
                self._updates[int(role[len("update"):])] = kernel
            self._paths[role], self._reasons[role] = "compiled", None
            del self._pending[role]

    def reward(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
               time: int = 0) -> np.ndarray:
        """The symbolic stage reward of ``B`` sets at the plant's step ``time``
        (interpreted; for the root)."""
        if self._reward is None:
            raise InvalidInputError("the kernel has no symbolic reward (has_rewards is False)")
        bsz = len(centers)
        rows = {"c": centers, "X": shapes.reshape(bsz, -1), "C": covs.reshape(bsz, -1)}
        if self.timed:
            rows["t"] = np.full((bsz, 1), float(time))
        out = self._reward(rows)
        return out["stage_reward"][:, 0]

    @property
    def has_rewards(self) -> bool:
        """Whether the kernel scores the children itself."""
        return self.reward_reason is None

    @staticmethod
    def bind(problem: PlanningProblem) -> KernelInputs:
        """The shared inputs of ``problem`` (bias set, noise), once per solve."""
        bias = problem.bias_set
        if problem.model.nd:
            val, vec = np.linalg.eigh(bias.shape)
        else:
            val, vec = np.zeros(0), np.zeros((0, 0))
        shared = dict(zip(SHARED_NAMES, (bias.center, vec.T.ravel(), bias.shape.ravel(),
                                         np.asarray(problem.noise_cov, dtype=float).ravel()),
                          strict=True))
        return KernelInputs(np.clip(val, 0.0, None), shared, problem.time)

    def factor(self, shapes: np.ndarray, inputs: KernelInputs
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Axes and semi-axes of the joint ellipsoids of ``B`` parent sets."""
        return factor(shapes, inputs.bias_eigenvalues)

    def children(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
                 factors: tuple[np.ndarray, np.ndarray, np.ndarray], step: int,
                 inputs: KernelInputs) -> tuple[np.ndarray, ...]:
        """All ``K`` children ``S_step`` of ``B`` parents, ``B·K`` rows parent by parent.

        Returns ``(c, X, C)`` and, when the rewards are symbolic, also the stage
        and terminal rewards of each child. ``factors`` are :meth:`factor`'s rows,
        ``inputs`` :meth:`bind`'s values for the problem being solved.
        """
        rows = self._rows(centers, shapes, covs, factors, inputs.time + step)
        return self._finish(self._predict(rows, inputs.shared), step, inputs.time + step)

    def held(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
             factors: tuple[np.ndarray, np.ndarray, np.ndarray], step: int,
             inputs: KernelInputs, u: np.ndarray) -> tuple[np.ndarray, ...]:
        """One child ``S_step`` of each of ``B`` sets, set ``b`` under input ``u[b]``.

        The step a held input (move blocking) takes after the first; returns as
        :meth:`children`. Its function (the node with ``u`` an input) is built and
        compiled on first use.
        """
        if self._held is None:
            node, _ = _node(self._problem)
            self._held = self._prepare("held", node, self._compile, SHARED_NAMES)[0]
        rows = {**self._rows(centers, shapes, covs, factors, inputs.time + step), "u": u}
        return self._finish(self._held(rows, inputs.shared), step, inputs.time + step)

    def _rows(self, centers: np.ndarray, shapes: np.ndarray, covs: np.ndarray,
              factors: tuple[np.ndarray, np.ndarray, np.ndarray],
              time: int = 0) -> dict[str, np.ndarray]:
        bsz, n = centers.shape
        axes, semi, semi_d = factors
        rows = {"c": centers, "X": shapes.reshape(bsz, n * n), "C": covs.reshape(bsz, n * n),
                "V": axes, "s": semi, "sd": semi_d}
        if self.timed:
            rows["t"] = np.full((bsz, 1), float(time))
        return rows

    def _finish(self, outs: dict[str, np.ndarray], step: int,
                time: int = 0) -> tuple[np.ndarray, ...]:
        """The kernel's named outputs as sets, after the updates scheduled at ``step``
        (the plant's step ``time``)."""
        n = self.n
        size = outs["c_next"].size // n
        outs = {name: o.reshape(size, -1) for name, o in outs.items()}
        for index, at in enumerate(self._steps):
            if at != step:
                continue
            axes_u, semi_u, _ = factor(outs["X_next"].reshape(size, n, n))
            rows = {"c": outs["c_next"], "X": outs["X_next"], "C": outs["C_next"],
                    "V": axes_u, "s": semi_u}
            if self.timed:
                rows["t"] = np.full((size, 1), float(time))
            upd = self._updates[index](rows)
            outs = {name: o.reshape(size, -1) for name, o in upd.items()}
        sets = (outs["c_next"], outs["X_next"].reshape(size, n, n),
                outs["C_next"].reshape(size, n, n))
        if "stage_reward" in outs:
            return (*sets, outs["stage_reward"][:, 0], outs["terminal_reward"][:, 0])
        return sets


_CACHE: Cache[LevelKernel] = Cache("planner level kernels", KERNEL_CACHE_SIZE)


def input_set(problem: PlanningProblem) -> np.ndarray:
    """``problem.inputs``, the discrete input set the kernel and the tree planners need."""
    if problem.inputs is None:
        raise InvalidInputError("a discrete input set (problem.inputs) is needed")
    return problem.inputs


def _structure_key(problem: PlanningProblem, compile: bool | str) -> tuple:
    meas = tuple((m.step, m.name, np.asarray(m.noise_cov, float).tobytes(),
                  None if m.bias_shape is None else np.asarray(m.bias_shape, float).tobytes())
                 for m in problem.measurements)
    return (id(problem.model), repr(problem.stage_reward), repr(problem.terminal),
            input_set(problem).tobytes(), problem.points_per_axis,
            float(problem.jacobian_weight), bool(problem.inflate), problem.gain,
            float(problem.gain_weight), meas, compile)


def trusted_set(center: np.ndarray, shape: np.ndarray, cov: np.ndarray) -> GaussianSet:
    """A :class:`GaussianSet` from the kernel's arrays, without re-validation."""
    return GaussianSet._new(center, shape, cov)


def batched_only(problem: PlanningProblem) -> str | None:
    """Why ``problem`` needs the batched numpy path, or ``None`` if the kernel serves it.

    The linearization-error bounds of ``inflate=True`` probe the model at the
    extreme directions of each component's curvature, and the combined gain with a
    bounded measurement bias searches over the outer sum's ``p``
    (``setnmpc.remainder``, :func:`setnmpc.update_batch`); neither is in the
    kernel, so those problems run on the batched path, which says so in
    ``Plan.stats["fallback_reason"]``.
    """
    if problem.inflate:
        return ("inflate=True: the componentwise linearization-error bounds run on the "
                "batched path")
    if problem.gain == "combined" and any(m.bias_shape is not None
                                          for m in problem.measurements):
        return ("combined gain with a bounded measurement bias: the outer-sum-aware gain "
                "runs on the batched path")
    return None


def level_kernel(problem: PlanningProblem, compile: bool | str = True) -> LevelKernel:
    """The kernel of ``problem``'s structure, built once per process (LRU cache).

    ``compile``: ``True`` compiles unless turned off (``SETNMPC_COMPILE=0``),
    ``"force"`` compiles regardless, ``False`` interprets.

    Raises
    ------
    KernelUnavailable
        When the model cannot be written as an SX graph, or for the options of
        :func:`batched_only`.
    """
    reason = batched_only(problem)
    if reason is not None:
        raise KernelUnavailable(reason)
    kernel = _CACHE.get_or_build(_structure_key(problem, compile),
                                 lambda: LevelKernel(problem, compile=compile),
                                 owner=problem.model)
    kernel.refresh()
    return kernel
