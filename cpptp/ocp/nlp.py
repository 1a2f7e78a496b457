"""Turn (robot dynamics, problem terms, method, guess) into an NLP for IPOPT (internal).

Decision variables, all on the scaled time ``s = t / t_e ∈ [0, 1]``:

* ``X`` (2n, N+1): node states ``(q, q̇)``; with the torque as a state
  (``SolverOptions.torque_state``) (3n, N+1): ``(q, q̇, ω)``, ``τ = u_s ∘ ω``;
* ``W`` (n, N): controls scaled per joint, ``u = u_s ∘ w``, with ``u_s`` the
  torque that gives the joint its reference acceleration at the start (keeps
  the variables of order one for IPOPT even for a UR5 wrist, whose torque
  limit would accelerate it at 10⁵ rad/s²); with the torque as a state the
  torque rate, ``τ̇ = r_s ∘ w`` (``r_s`` the torque-rate limit where set);
* ``A`` (n, N d): accelerations at the collocation points (implicit collocation);
* ``Z``: collocation states (2n, N d) or Hermite–Simpson midpoints (2n, N);
* ``t_e`` where it is free.

Bounds carry the start and goal states, the speed limits (on every state
variable, collocation points included) and the joint range; acceleration
limits are constraints on the forward dynamics at every state variable.
With the torque as a state, the torque rate is bounded on ``W`` and the
jerk by ``(q̈_{i+1} − q̈_i) / h`` on every interval; the torque starts (and,
with a hard goal, ends) at the boundary's static torque, so ``q̈`` starts and
ends at 0 (a soft goal: an equality row ``q̈(t_e) = 0``).
With a scene, the obstacle rows of :class:`cpptp.ocp.collision.CollisionModel`
come last.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..robots.base import Robot
from .defects import Transcribed, transcribe
from .torque_state import jerk_rows, rest_torque, soft_goal_rest
from .dynamics import SymbolicDynamics
from .problems import Terms
from .transcription import Method

if TYPE_CHECKING:
    from .collision import CollisionModel
    from .guess import GuessEvaluator

#: Indices into the decision vector ``x`` or the constraint vector ``g``.
Index = NDArray[np.intp]
#: The solution's blocks by name (``X``, ``W``, ``Z``, ... as arrays in their shapes, ``U`` the
#: torques, Nm) and ``T``, the duration ``t_e`` (a float), s.
Parts = dict[str, Any]


@dataclass
class NLP:
    nlp: dict[str, ca.MX]
    lbx: NDArray[np.float64]
    ubx: NDArray[np.float64]
    lbg: NDArray[np.float64]
    ubg: NDArray[np.float64]
    initial: Callable[[GuessEvaluator], NDArray[np.float64]]  # GuessEvaluator -> x0 vector
    unpack: Callable[[ArrayLike], Parts]  # vector -> dict(X, W, T, Z, ..., U)
    objective: ca.Function  # vector -> unscaled objective
    speed_index: Index  # (N, n, m): x-indices of joint speeds that belong to interval i
    acc_index: Index | None  # (N, n, m'): g-indices of the acceleration constraints of interval i
    acc_in_x: Index | None   # (N, n, d): or x-indices of acceleration variables (implicit collocation)
    acc_scale: NDArray[np.float64]  # (n,): acceleration variable = q̈ / acc_scale
    position_index: Index    # (N, n, m): x-indices of joint positions that belong to interval i
    torque_state: bool = False  # the torque a state (rows 2n…3n of X), its rate the control
    jerk_index: Index | None = None  # (N, n, 1): g-indices of the jerk rows (value = jerk / jerk_scale)
    jerk_scale: NDArray[np.float64] | None = None  # (n,): rad/s³


class _Vars:
    def __init__(self) -> None:
        self.syms: list[ca.MX] = []
        self.lb: list[NDArray[np.float64]] = []
        self.ub: list[NDArray[np.float64]] = []
        self.names: list[str] = []

    def add(self, name: str, rows: int, cols: int, lb: ArrayLike, ub: ArrayLike) -> tuple[ca.MX, Index]:
        sym = ca.MX.sym(name, rows, cols)
        offset = sum(s.numel() for s in self.syms)
        self.syms.append(sym)
        self.names.append(name)
        shape = (rows, cols)
        # column-major flattening, as CasADi's vec()
        for store, val in ((self.lb, lb), (self.ub, ub)):
            store.append(np.broadcast_to(np.asarray(val, dtype=float), shape).ravel(order="F"))
        return sym, offset + np.arange(rows * cols).reshape(shape, order="F")

    def vector(self) -> ca.MX:
        return ca.vertcat(*[ca.vec(s) for s in self.syms])


#: Floor of the mass-matrix diagonal in the torque scaling, kg m²: keeps the
#: division finite for a joint with no inertia at all (never met by a real model).
MIN_INERTIA = 1e-12
#: Smallest torque scale, as a fraction of the torque limit: keeps a joint with a
#: tiny reference torque from being scaled into variables of order 1e3 or more.
MIN_TORQUE_SCALE = 1e-3


@dataclass(frozen=True)
class Scaling:
    """Variable scales and state bounds of one robot (all shape (n,) or (2n,))."""

    max_torque: NDArray[np.float64]   # Nm
    torque: NDArray[np.float64]       # u = torque ∘ w, Nm
    acceleration: NDArray[np.float64]  # acceleration variable = q̈ / acceleration, rad/s²
    state_lower: NDArray[np.float64]  # (q_lo, −v_max)
    state_upper: NDArray[np.float64]  # (q_hi, v_max)
    has_acceleration_limit: bool
    torque_state: bool = False        # X carries ω = τ / torque (state_lower, state_upper then (3n,))
    rate: NDArray[np.float64] | None = None       # τ̇ = rate ∘ w, Nm/s (torque_state only)
    max_rate: NDArray[np.float64] | None = None   # |τ̇| bound, Nm/s (inf where none)

    @property
    def nx(self) -> int:
        """Rows of a state variable: ``2n``, or ``3n`` with the torque as a state."""
        return self.state_lower.size


#: Torque-rate scale where the robot sets no torque-rate limit, 1/s: the torque scale per 0.1 s.
RATE_SCALE_PER_TORQUE = 10.0


def _scaling(robot: Robot, terms: Terms, torque_state: bool = False) -> Scaling:
    n = robot.n_dof
    lim = robot.limits
    tmax = np.asarray(lim.max_torque, dtype=float)
    has_acc = lim.max_joint_acceleration is not None
    # Scale of the torque variables: the torque that gives the joint its reference
    # acceleration at the start (the acceleration limit, else the torque limit's).
    # For a UR5 wrist this is ~1e-3 of the torque limit, so scaling by the limit
    # would leave IPOPT a badly conditioned problem.
    m_diag = np.maximum(np.diag(robot.mass_matrix(terms.x0[:n])), MIN_INERTIA)
    a_ref = np.asarray(lim.max_joint_acceleration, dtype=float) if has_acc else tmax / m_diag
    uscale = np.minimum(tmax, np.maximum(m_diag * a_ref, MIN_TORQUE_SCALE * tmax))
    ascale = np.minimum(a_ref, tmax / m_diag)
    vmax = np.asarray(lim.max_joint_speed, dtype=float)
    qlo = lim.lower_position if lim.lower_position is not None else np.full(n, -np.inf)
    qhi = lim.upper_position if lim.upper_position is not None else np.full(n, np.inf)
    if not torque_state:
        return Scaling(tmax, uscale, ascale, np.r_[qlo, -vmax], np.r_[qhi, vmax], has_acc)
    wmax = tmax / uscale
    rate_limit = lim.max_torque_rate
    max_rate = np.full(n, np.inf) if rate_limit is None else np.asarray(rate_limit, dtype=float)
    rate = RATE_SCALE_PER_TORQUE * uscale if rate_limit is None else max_rate.copy()
    return Scaling(tmax, uscale, ascale, np.r_[qlo, -vmax, -wmax], np.r_[qhi, vmax, wmax], has_acc,
                   True, rate, max_rate)


@dataclass(frozen=True)
class Blocks:
    """Symbolic (SX) building blocks of one interval: symbols, the ODE, the running cost."""

    n: int
    xs: ca.SX             # state (nx,)
    ws: ca.SX             # scaled control (n,)
    hs: ca.SX             # interval length in scaled time
    es: ca.SX             # Coulomb smoothing width (SX)
    eps: ca.MX            # the NLP's parameter (MX) that es stands for
    u_of_w: ca.SX         # torque at the symbols xs, ws, Nm (torque_of(xs, ws))
    torque_scale: NDArray[np.float64]
    dyn: SymbolicDynamics
    lag: ca.Function      # L(x, w)
    acc: ca.Function      # q̈(x, w, eps)
    nx: int = 0           # rows of a state: 2n, or 3n with the torque as a state
    rate_scale: NDArray[np.float64] | None = None   # τ̇ = rate_scale ∘ w (torque as a state)

    @property
    def torque_state(self) -> bool:
        return self.rate_scale is not None

    def torque_of(self, x: ca.SX, w: ca.SX) -> ca.SX:
        """The torque at state ``x`` under scaled control ``w``, Nm: ``u_s ∘ w``, or ``u_s ∘ ω`` of the state."""
        if self.torque_state:
            return ca.DM(self.torque_scale) * x[2 * self.n:]
        return ca.DM(self.torque_scale) * w

    def rate_of(self, w: ca.SX) -> ca.SX:
        """``ω̇`` of the scaled torque state under control ``w``, 1/s (torque as a state only)."""
        assert self.rate_scale is not None
        return ca.DM(self.rate_scale / self.torque_scale) * w

    def rhs(self, x: ca.SX, w: ca.SX) -> ca.SX:
        """``ẋ`` of state ``x`` (``(q̇, q̈)``, and ``ω̇`` with the torque as a state) under control ``w``."""
        n2 = 2 * self.n
        xd = self.dyn.ode_eps(x[:n2], self.torque_of(x, w), self.es)
        return ca.vertcat(xd, self.rate_of(w)) if self.torque_state else xd

    def f_aug(self, z: ca.SX, w: ca.SX) -> ca.SX:
        """State plus running cost: ``(ẋ, L)`` of ``z = (x, ∫L)``."""
        return ca.vertcat(self.rhs(z[:self.nx], w), self.lag(z[:self.nx], w))


def _blocks(robot: Robot, dyn: SymbolicDynamics, terms: Terms, sc: Scaling) -> Blocks:
    n = robot.n_dof
    xs, ws, hs = ca.SX.sym("x", sc.nx), ca.SX.sym("w", n), ca.SX.sym("h")
    es = ca.SX.sym("eps")  # Coulomb smoothing width, the NLP's parameter
    P = ca.MX.sym("eps")
    u_of_w = ca.DM(sc.torque) * (xs[2 * n:] if sc.torque_state else ws)
    lag = ca.Function("L", [xs, ws], [ca.SX(terms.lagrange(xs[:2 * n], u_of_w))])
    acc = ca.Function("acc", [xs, ws, es], [dyn.forward_dynamics_eps(xs[:n], xs[n:2 * n], u_of_w, es)])
    return Blocks(n, xs, ws, hs, es, P, u_of_w, sc.torque, dyn, lag, acc, sc.nx, sc.rate)


@dataclass
class Decision:
    """The node states, controls and duration every transcription has."""

    vars: _Vars
    X: ca.MX
    x_idx: Index
    W: ca.MX
    T: ca.MX
    free_time: bool
    s_nodes: NDArray[np.float64]
    s_mid: NDArray[np.float64]
    x_lb: NDArray[np.float64]
    x_ub: NDArray[np.float64]

    @property
    def N(self) -> int:
        return self.s_mid.size

    @property
    def hvec(self) -> ca.MX:
        return ca.repmat(self.T / self.N, 1, self.N)


def _decision(robot: Robot, terms: Terms, big_n: int, sc: Scaling) -> Decision:
    v = _Vars()
    s_nodes = np.linspace(0.0, 1.0, big_n + 1)
    s_mid = 0.5 * (s_nodes[:-1] + s_nodes[1:])
    x_lb = np.tile(sc.state_lower[:, None], (1, big_n + 1))
    x_ub = np.tile(sc.state_upper[:, None], (1, big_n + 1))
    n2 = 2 * robot.n_dof
    x_lb[:n2, 0] = x_ub[:n2, 0] = terms.x0
    if terms.hard_goal:
        x_lb[:n2, -1] = x_ub[:n2, -1] = terms.xe
    if sc.torque_state:
        # the robot stands still before and after: q̈ = 0 at both ends, so the torque is static there
        x_lb[n2:, 0] = x_ub[n2:, 0] = rest_torque(robot, terms.x0) / sc.torque
        if terms.hard_goal:
            x_lb[n2:, -1] = x_ub[n2:, -1] = rest_torque(robot, terms.xe) / sc.torque
    X, x_idx = v.add("X", x_lb.shape[0], big_n + 1, x_lb, x_ub)
    if sc.torque_state:
        assert sc.max_rate is not None and sc.rate is not None
        wmax = sc.max_rate / sc.rate
    else:
        wmax = sc.max_torque / sc.torque
    W, _ = v.add("W", wmax.size, big_n, np.tile(-wmax, (big_n, 1)).T, np.tile(wmax, (big_n, 1)).T)
    free_time = terms.duration is None
    if terms.duration is None:
        T, _ = v.add("T", 1, 1, terms.min_duration, terms.max_duration)
    else:
        T = ca.MX(terms.duration)
    return Decision(v, X, x_idx, W, T, free_time, s_nodes, s_mid, x_lb, x_ub)


def _acceleration_limits(robot: Robot, b: Blocks, dv: Decision, tr: Transcribed, row: int
                         ) -> tuple[list[ca.MX], list[NDArray[np.float64]], list[NDArray[np.float64]], Index]:
    """Constraints ``|q̈| <= a_max`` at ``tr.acc_points``: (g blocks, lbg, ubg, acc_index)."""
    n, big_n = robot.n_dof, dv.N
    amax = np.asarray(robot.limits.max_joint_acceleration, dtype=float)
    g, lbg, ubg, blocks = [], [], [], []
    for xx, ww in tr.acc_points:
        a = b.acc.map(xx.shape[1])(xx, ww, b.eps)
        g.append(ca.vec(a))
        lbg.append(np.tile(-amax, xx.shape[1]))
        ubg.append(np.tile(amax, xx.shape[1]))
        blocks.append(row + np.arange(n * xx.shape[1]).reshape((n, xx.shape[1]), order="F"))
        row += n * xx.shape[1]
    # interval i: its start node, its end node (both under u_i), its interior points
    per = [blocks[0][:, :, None], blocks[1][:, :, None]]
    if tr.z_per:
        per.append(blocks[2].reshape(n, big_n, tr.z_per))
    return g, lbg, ubg, np.concatenate(per, axis=2).transpose(1, 0, 2)


def build(robot: Robot, dyn: SymbolicDynamics, terms: Terms, method: Method,
          collision: CollisionModel | None = None, torque_state: bool = False) -> NLP:
    """The NLP of ``method`` on ``robot``: scales, variables, dynamics defects, limits, obstacles, objective.

    ``torque_state``: the torque a state and its rate the control (``SolverOptions.torque_state``).
    """
    sc = _scaling(robot, terms, torque_state)
    b = _blocks(robot, dyn, terms, sc)
    dv = _decision(robot, terms, method.N, sc)
    tr = transcribe(method, robot, b, dv, sc)
    g = list(tr.defects)
    lbg = [np.zeros(sum(e.numel() for e in g))]
    ubg = [lbg[-1]]
    n = robot.n_dof

    def rows() -> int:
        return sum(e.numel() for e in g)

    if torque_state and not terms.hard_goal:
        g.append(soft_goal_rest(b, dv))
        lbg.append(np.zeros(n))
        ubg.append(np.zeros(n))
    acc_index = None
    if sc.has_acceleration_limit and tr.acc_points:
        g_a, lbg_a, ubg_a, acc_index = _acceleration_limits(robot, b, dv, tr, rows())
        g += g_a
        lbg += lbg_a
        ubg += ubg_a
    jerk_index = jerk_scale = None
    if torque_state and robot.limits.max_joint_jerk is not None:
        g_j, bound_j, jerk_index = jerk_rows(robot, b, dv, tr, rows())
        g.append(g_j)
        lbg.append(-bound_j)
        ubg.append(bound_j)
        jerk_scale = np.asarray(robot.limits.max_joint_jerk, dtype=float)
    if collision is not None and collision.active:
        g_c, lbg_c, ubg_c = collision.rows(dv.X[:2 * n, :], dv.T, dv.N)
        g.append(g_c)
        lbg.append(lbg_c)
        ubg.append(ubg_c)
    total = tr.running + terms.mayer(dv.X[:2 * n, -1], dv.T)
    vec = dv.vars.vector()
    nlp = {"x": vec, "p": b.eps, "f": total / terms.scale, "g": ca.vertcat(*g)}
    objective = ca.Function("J", [vec, b.eps], [total])
    return NLP(nlp, np.concatenate(dv.vars.lb), np.concatenate(dv.vars.ub), np.concatenate(lbg),
               np.concatenate(ubg), _initial(robot, sc, dv, tr), _unpacker(terms, sc, dv), objective,
               _interval_rows(dv, tr, slice(n, 2 * n)), acc_index, tr.acc_in_x, sc.acceleration,
               _interval_rows(dv, tr, slice(0, n)), torque_state, jerk_index, jerk_scale)


def _interval_rows(dv: Decision, tr: Transcribed, rows: slice) -> Index:
    """(N, n, m) x-indices of one block of state rows at interval i's nodes and inner points."""
    per = [dv.x_idx[rows, :-1, None], dv.x_idx[rows, 1:, None]]
    if tr.z_per:
        assert tr.z_idx is not None                 # a transcription with inner points has their indices
        n = per[0].shape[0]
        per.append(tr.z_idx[rows, :].reshape(n, dv.N, tr.z_per))
    return np.concatenate(per, axis=2).transpose(1, 0, 2)


def _initial(robot: Robot, sc: Scaling, dv: Decision, tr: Transcribed
             ) -> Callable[[GuessEvaluator], NDArray[np.float64]]:
    """``guess -> x0``: the decision vector of a :class:`GuessEvaluator`, clipped to the bounds."""
    n = robot.n_dof
    amax = robot.limits.max_joint_acceleration
    with_acc = "A" in dv.vars.names

    def states(guess: GuessEvaluator, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Guessed states ``(K, nx)``: ``(q, q̇)``, and ``ω`` with the torque as a state."""
        x = guess.states(s)
        return np.hstack([x, guess.torques(s) / sc.torque]) if sc.torque_state else x

    def controls(guess: GuessEvaluator) -> NDArray[np.float64]:
        """Guessed scaled controls ``(n, N)``: torques held, or the torque rates between the nodes."""
        if not sc.torque_state:
            return (guess.torques(dv.s_mid) / sc.torque).T
        assert sc.rate is not None and sc.max_rate is not None
        tau = np.clip(guess.torques(dv.s_nodes), dv.x_lb[2 * n:].T * sc.torque, dv.x_ub[2 * n:].T * sc.torque)
        rates = np.diff(tau, axis=0) / (guess.duration / dv.N)
        return (np.clip(rates, -sc.max_rate, sc.max_rate) / sc.rate).T

    def initial(guess: GuessEvaluator) -> NDArray[np.float64]:
        parts = [np.clip(states(guess, dv.s_nodes).T, dv.x_lb, dv.x_ub).ravel(order="F"),
                 controls(guess).ravel(order="F")]
        if dv.free_time:
            parts.append([guess.duration])
        if tr.z_times is not None:
            zs = np.clip(states(guess, tr.z_times).T, sc.state_lower[:, None], sc.state_upper[:, None])
            parts.append(zs.ravel(order="F"))
            if with_acc:
                # accelerations consistent with the guessed torques at the guessed states
                u_mid = guess.torques(dv.s_mid)
                xn = states(guess, dv.s_nodes)
                if sc.torque_state:
                    pairs = ((zs.T, zs.T[:, 2 * n:] * sc.torque), (xn[:-1], xn[:-1, 2 * n:] * sc.torque),
                             (xn[1:], xn[1:, 2 * n:] * sc.torque))
                else:
                    pairs = ((zs.T, np.repeat(u_mid, tr.z_per, axis=0)), (xn[:-1], u_mid), (xn[1:], u_mid))
                for states_k, torques in pairs:
                    a0 = np.array([robot.forward_dynamics(z[:n], z[n:2 * n], uu)
                                   for z, uu in zip(states_k, torques)])
                    if amax is not None:             # sc.has_acceleration_limit
                        a0 = np.clip(a0, -amax, amax)
                    parts.append((a0 / sc.acceleration).T.ravel(order="F"))
        return np.concatenate(parts)

    return initial


def _unpacker(terms: Terms, sc: Scaling, dv: Decision) -> Callable[[ArrayLike], Parts]:
    """``vector -> dict(X, W, T, Z, …, U)``: the solution's blocks in their shapes."""
    offsets = np.cumsum([0] + [s.numel() for s in dv.vars.syms])
    shapes = [s.shape for s in dv.vars.syms]
    order = list(dv.vars.names)

    def unpack(sol: ArrayLike) -> Parts:
        sol = np.asarray(sol, dtype=float).ravel()
        out: Parts = {}
        for i, name in enumerate(order):
            out[name] = sol[offsets[i]:offsets[i + 1]].reshape(shapes[i], order="F")
        out["T"] = float(out["T"][0, 0]) if terms.duration is None else float(terms.duration)   # dv.free_time
        if sc.torque_state:
            # the torque at the nodes; the rate of each interval from its two ends, so that the sampled
            # torque is continuous to round-off (the NLP's own W agrees to the defects' tolerance)
            n = sc.torque.size
            tau = out["X"][2 * n:] * sc.torque[:, None]
            out["X"] = out["X"][:2 * n]
            out["Tau"] = tau
            out["U"] = tau[:, :-1]
            out["Rate"] = np.diff(tau, axis=1) / (out["T"] / dv.N)
        else:
            out["U"] = out["W"] * sc.torque[:, None]
        return out

    return unpack
