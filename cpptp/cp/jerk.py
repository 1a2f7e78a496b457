"""A jerk- and torque-rate-limited profile along a path: a time-domain NLP in ``s`` (issue 17, item 1).

The motion is ``s(t)`` with piecewise-constant jerk ``s⃛ = j_k`` on ``N`` equal
steps of length ``h = T / N``: on step ``k`` (``τ = t − k h``)

    s = s_k + v_k τ + u_k τ²/2 + j_k τ³/6,   ṡ = v_k + u_k τ + j_k τ²/2,   s̈ = u_k + j_k τ,

so ``s, ṡ, s̈`` are continuous and the joint acceleration ``q̈ = q' s̈ + q'' ṡ²``
has no jump.  CasADi/IPOPT minimises ``T`` subject to, at every node (and, for
the jerk and the torque rate, at both ends of every step):

    |q' ṡ| <= q̇_max,  |q' s̈ + q'' ṡ²| <= q̈_max,  |q' s⃛ + 3 q'' ṡ s̈ + q''' ṡ³| <= q⃛_max,
    |a s̈ + b ṡ² + c + d ṡ + r| <= τ_max,
    |(a' s̈ + b' ṡ² + c' + d' ṡ) ṡ + a s⃛ + 2 b ṡ s̈ + d s̈| <= τ̇_max,

with ``q', q'', a, b, c, d, r`` of the projection (docs/theory.md eq. 4)
interpolated linearly between the DP's grid points and ``q''', a', b', c',
d'`` their differences along ``s``.  It starts from the time-optimal DP
profile, stretched in time.  What it guarantees is what the audit says:
the result is checked by :meth:`cpptp.Trajectory.audit` (exactly sampled, at
the controller period), limits that fail between nodes are tightened and
the NLP solved again, and a motion that still fails is ``LIMITS_EXCEEDED``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..status import Status
from ..samplers import Samples
from ..trajectory import Trajectory

if TYPE_CHECKING:
    from ..paths.base import Path
    from ..robots.base import Robot
    from .profile import ProfileSampler
    from .projection import PathDynamics

#: Steps of the time grid: the duration's discretisation error falls as ``1/N²``
#: (a switch of the jerk between nodes is an intermediate jerk on one step).
DEFAULT_STEPS = 200
#: Shortest step, s (a step of zero length would repeat a node time).
SHORTEST_STEP = 1e-6
#: Tightening rounds after the first solve where a limit fails between nodes.
TIGHTENING_ROUNDS = 3
#: IPOPT's tolerances and iteration cap.
IPOPT_OPTIONS: dict[str, Any] = {"ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 3000, "ipopt.sb": "yes",
                 "ipopt.print_level": 0, "print_time": False}


class JerkProfileSampler:
    """Exact motion of a piecewise-constant-jerk profile ``s(t)`` on ``N`` equal steps (module docstring).

    Parameters
    ----------
    robot, path
        The robot (torques by its ``rnea``) and the path ``q(s)``.
    t : ndarray, shape (N+1,)
        Node times, s.
    s, v, u : ndarray, shape (N+1,)
        ``s``, ``ṡ`` (1/s) and ``s̈`` (1/s²) at the nodes.
    j : ndarray, shape (N,)
        ``s⃛`` on each step, 1/s³.
    """

    def __init__(self, robot: Robot, path: Path, t: NDArray[np.float64], s: NDArray[np.float64],
                 v: NDArray[np.float64], u: NDArray[np.float64], j: NDArray[np.float64]) -> None:
        self.robot, self.path = robot, path
        self.t, self.s, self.v, self.u, self.j = t, s, v, u, j
        self.duration = float(t[-1])
        #: Times where the path jerk switches, s.
        self.breakpoints = t

    def path_state(self, times: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``s, ṡ, s̈`` at ``times`` (K,), each (K,)."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.j.size - 1)
        tau = times - self.t[i]
        j = self.j[i]
        s = self.s[i] + self.v[i] * tau + self.u[i] * tau ** 2 / 2 + j * tau ** 3 / 6
        sd = self.v[i] + self.u[i] * tau + j * tau ** 2 / 2
        return np.clip(s, 0.0, 1.0), np.maximum(sd, 0.0), self.u[i] + j * tau

    def sample(self, times: ArrayLike) -> Samples:
        s, sd, sdd = self.path_state(times)
        q, dq, ddq = self.path.evaluate(s)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
        return q, qd, qdd, self.robot.rnea_batch(q, qd, qdd)


@dataclass(frozen=True)
class JerkProfile:
    """What :func:`jerk_limited_profile` found: a status, a sentence and (where IPOPT converged) the motion."""

    status: Status
    message: str
    trajectory: Trajectory | None
    duration: float
    rounds: int
    solve_time: float = 0.0


def jerk_limited_profile(robot: Robot, path: Path, pd: PathDynamics, guess: Trajectory, guess_duration: float,
                         period: float | None, steps: int = DEFAULT_STEPS) -> JerkProfile:
    """Minimum-time ``s(t)`` with piecewise-constant jerk under every joint limit, warm-started from ``guess``.

    Parameters
    ----------
    robot, path, pd
        The robot, the path and its projection on the DP's grid.
    guess : Trajectory
        The time-optimal DP motion (its sampler a :class:`~cpptp.cp.ProfileSampler`), ``guess_duration``
        s long; its boundary speeds are the profile's (rest to rest, or ``cp.solve``'s
        ``start_speed`` and ``end_speed``).
    period : float or None
        The controller period of the audit that judges the result, s.
    steps : int
        ``N``.

    Returns
    -------
    JerkProfile
        ``OK`` where IPOPT converged and the audit at ``period`` passes, else
        ``LIMITS_EXCEEDED`` (the motion kept) or ``NOT_CONVERGED`` /
        ``NUMERICAL_FAILURE`` (no motion), each with a message.
    """
    import casadi as ca

    lim = robot.limits
    sampler_guess = cast("ProfileSampler", guess.sampler)     # the DP's motion
    scale = _scales(robot, pd, guess_duration)
    # the DP's boundary speeds (cp.solve's start_speed, end_speed), 1/s
    _, (v_start, v_end), _ = sampler_guess.path_state(np.array([0.0, guess_duration]))
    state0 = _initial_state(sampler_guess, guess_duration * scale, guess_duration, steps, v_start, v_end)
    shrink = {key: np.ones(robot.n_dof) for key in ("speed", "acceleration", "torque", "jerk", "torque rate")}
    message, rounds, result, solve_time = "", 0, None, 0.0
    nlp, unpack, bounds, lbx, ubx = _nlp(ca, pd, lim, steps, float(v_start), float(v_end))
    solver = ca.nlpsol("jerk", "ipopt", nlp, IPOPT_OPTIONS)
    for rounds in range(1, TIGHTENING_ROUNDS + 2):
        lbg, ubg = bounds(shrink)
        started = time.perf_counter()
        sol = solver(x0=state0, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx)
        solve_time += time.perf_counter() - started
        stats = solver.stats()
        if not stats.get("success", False):
            code = str(stats.get("return_status", "unknown"))
            status = Status.NOT_CONVERGED if "Maximum" in code else Status.NUMERICAL_FAILURE
            return JerkProfile(status, f"the jerk-limited NLP did not converge: IPOPT {code}", None, float("nan"),
                               rounds, solve_time)
        xv = np.asarray(sol["x"], dtype=float).ravel()
        t, s, v, u, j = unpack(xv)
        sampler = JerkProfileSampler(robot, path, t, s, v, u, j)
        trajectory = Trajectory(t, *sampler.sample(t), source="dp_jerk", sampler=sampler,
                                joint_names=robot.joint_names, robot_name=robot.name)
        audit = trajectory.audit(robot, period=period)
        result = JerkProfile(Status.OK, f"jerk-limited profile found: t_e = {t[-1]:.6g} s", trajectory,
                             float(t[-1]), rounds, solve_time)
        if audit.ok:
            return result
        failing = [c for c in audit.checks if c.ratio > 1.0 + audit.tolerance]
        worst = max(failing, key=lambda c: c.ratio) if failing else audit.worst()
        message = (f"the jerk-limited profile passes the {worst.limit} limit of joint {worst.joint} "
                   f"({robot.joint_names[worst.joint]!r}) between its nodes: {worst.ratio:.7g} x at t = "
                   f"{worst.time:.6g} s after {rounds - 1} tightening round{'s' if rounds != 2 else ''}")
        if not failing or not np.all(np.isfinite([c.ratio for c in failing])):
            break
        for c in failing:
            if c.limit in shrink:
                shrink[c.limit][c.joint] *= (1.0 - 1e-7) / c.ratio
        state0 = xv
    assert result is not None
    return JerkProfile(Status.LIMITS_EXCEEDED, message, result.trajectory, result.duration, rounds, solve_time)


def jerk_limited(robot: Robot, path: Path, pd: PathDynamics, guess: Trajectory, guess_duration: float,
                 period: float | None, steps: int) -> dict[str, Any]:
    """:func:`jerk_limited_profile` as the ``CPResult`` fields it replaces (status, message, duration, cost, trajectory)."""
    found = jerk_limited_profile(robot, path, pd, guess, guess_duration, period, steps)
    return dict(status=found.status, message=found.message + f" (jerk-limited NLP, {steps} steps, "
                f"{found.rounds} round{'s' if found.rounds != 1 else ''})", duration=found.duration,
                cost=found.duration, trajectory=found.trajectory)


def _scales(robot: Robot, pd: PathDynamics, duration: float) -> float:
    """How much longer than the DP's the first guess is: by the time each joint needs to build up its acceleration."""
    lim = robot.limits
    extra = 0.0
    if lim.max_joint_jerk is not None and lim.max_joint_acceleration is not None:
        extra = float(np.max(lim.max_joint_acceleration / lim.max_joint_jerk))
    return 1.0 + 2.0 * extra / duration + 0.01


def _initial_state(sampler: ProfileSampler, duration: float, dp_duration: float, steps: int, v_start: float,
                   v_end: float) -> NDArray[np.float64]:
    """The DP's ``s(t)`` stretched to ``duration``, its ends at the boundary speeds: ``[T, s, v, u, j]``."""
    stretch = dp_duration / duration
    t = np.linspace(0.0, duration, steps + 1)
    s, sd, sdd = sampler.path_state(t * stretch)
    v, u = sd * stretch, sdd * stretch ** 2
    s[0], s[-1], v[0], v[-1], u[0], u[-1] = 0.0, 1.0, v_start, v_end, 0.0, 0.0
    j = np.diff(u) / (duration / steps)
    return np.concatenate([[duration], s, v, u, j])


def _nlp(ca: Any, pd: PathDynamics, lim: Any, steps: int, v_start: float, v_end: float) -> tuple[Any, ...]:
    """The NLP of the module docstring: its CasADi dict, how to unpack a solution, and the bounds.

    Parameters
    ----------
    ca : module
        ``casadi`` (imported by the caller, which needs it only here).
    pd : PathDynamics
        The projection on the DP's grid (``N_s + 1`` points): ``q', q'', a, b,
        c, d, r`` interpolated linearly in ``s``, their slopes by
        ``numpy.gradient``.
    lim : JointLimits
        The robot's limits; a jerk, torque-rate or acceleration limit of None
        has no rows.
    steps : int
        ``N``, the equal time steps.
    v_start, v_end : float
        ``ṡ`` at both ends, 1/s.

    Returns
    -------
    nlp : dict
        ``{"x", "f", "g"}`` for ``casadi.nlpsol``: variables ``x = [T, s (N+1),
        v (N+1), u (N+1), j (N)]`` (``h = T / N``), cost ``T``, rows ``g``: the
        step equations (equalities), then per node the speed (also mid-step),
        acceleration, torque and, at both ends of each step, jerk and torque
        rate (one row per joint).
    unpack : callable
        ``x`` (as returned) to ``t, s, v, u, j`` (node times, s; ``v`` clipped at 0).
    bounds : callable
        Per-limit, per-joint factors (``shrink``, keyed ``"speed"``, ``"acceleration"``,
        ``"torque"``, ``"jerk"``, ``"torque rate"``) to ``lbg, ubg``.
    lbx, ubx : ndarray
        The variables' bounds: ``s`` in [0, 1] from 0 to 1, ``v >= 0`` from
        ``v_start`` to ``v_end``, ``u`` 0 at both ends (the robot at rest, or
        cruising, before and after), ``T >= N`` :data:`SHORTEST_STEP`.
    """
    n, N = pd.n_dof, steps
    grid = pd.s

    def slope(y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.gradient(y, grid, axis=0)

    tables = {"dq": pd.dq, "ddq": pd.ddq, "dddq": slope(pd.ddq), "a": pd.a, "b": pd.b, "c": pd.c,
              "d": pd.viscous, "r": pd.coulomb, "da": slope(pd.a), "db": slope(pd.b), "dc": slope(pd.c),
              "dd": slope(pd.viscous)}
    look = {key: ca.interpolant(key, "linear", [grid.tolist()], np.asarray(val).ravel(order="C").tolist())
            for key, val in tables.items()}
    head = ca.SX.sym("T")
    steps_h = [head / N] * N
    S, V, U = (ca.SX.sym(name, N + 1) for name in ("s", "v", "u"))
    J = ca.SX.sym("j", N)
    g: list[Any] = []
    #: per row of g: its limit (a key of ``shrink``, "" for an equality) and joint
    row_limit: list[str] = []
    row_joint: list[int] = []
    bound_of = {"speed": lim.max_joint_speed, "acceleration": lim.max_joint_acceleration, "torque": lim.max_torque,
                "jerk": lim.max_joint_jerk, "torque rate": lim.max_torque_rate}

    def add(expr: Any, limit: str = "") -> None:
        """Rows ``expr`` (n of them, one per joint, within ``±limit``), or equalities (``limit`` "")."""
        g.append(expr)
        size = int(expr.shape[0])
        row_limit.extend([limit] * size)
        row_joint.extend(range(size) if limit else [0] * size)

    for k in range(N):
        h = steps_h[k]
        add(S[k + 1] - (S[k] + V[k] * h + U[k] * h ** 2 / 2 + J[k] * h ** 3 / 6))
        add(V[k + 1] - (V[k] + U[k] * h + J[k] * h ** 2 / 2))
        add(U[k + 1] - (U[k] + J[k] * h))

    def at(key: str, s: Any) -> Any:
        return ca.reshape(look[key](s), n, 1)

    for k in range(N):
        # the speed mid-step: ṡ peaks inside a step where s̈ changes sign there
        half = steps_h[k] / 2
        s_mid = S[k] + V[k] * half + U[k] * half ** 2 / 2 + J[k] * half ** 3 / 6
        v_mid = V[k] + U[k] * half + J[k] * half ** 2 / 2
        add(at("dq", s_mid) * v_mid, "speed")
    for k in range(N + 1):
        s, v, u = S[k], V[k], U[k]
        dq, ddq = at("dq", s), at("ddq", s)
        add(dq * v, "speed")
        if lim.max_joint_acceleration is not None:
            add(dq * u + ddq * v ** 2, "acceleration")
        add(at("a", s) * u + at("b", s) * v ** 2 + at("c", s) + at("d", s) * v + at("r", s), "torque")
        for jk in ([J[k - 1]] if k > 0 else []) + ([J[k]] if k < N else []):
            if lim.max_joint_jerk is not None:
                add(dq * jk + 3 * ddq * v * u + at("dddq", s) * v ** 3, "jerk")
            if lim.max_torque_rate is not None:
                add((at("da", s) * u + at("db", s) * v ** 2 + at("dc", s) + at("dd", s) * v) * v
                    + at("a", s) * jk + 2 * at("b", s) * v * u + at("d", s) * u, "torque rate")
    x = ca.vertcat(head, S, V, U, J)
    big = np.inf
    m = 1
    lbx = np.concatenate([np.full(m, SHORTEST_STEP * N / m), np.zeros(N + 1), np.zeros(N + 1),
                          np.full(N + 1, -big), np.full(N, -big)])
    ubx = np.concatenate([np.full(m, big), np.ones(N + 1), np.full(N + 1, big), np.full(N + 1, big),
                          np.full(N, big)])
    s0, v0, u0 = m, m + N + 1, m + 2 * N + 2      # where s, v, u start in x
    for offset, value in ((s0, 0.0), (v0, v_start), (u0, 0.0)):
        lbx[offset] = ubx[offset] = value
    lbx[s0 + N] = ubx[s0 + N] = 1.0                # s at the end: 1
    lbx[v0 + N] = ubx[v0 + N] = v_end
    lbx[u0 + N] = ubx[u0 + N] = 0.0                # u at the end

    def unpack(xv: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        s_, v_, u_ = xv[s0:s0 + N + 1], xv[v0:v0 + N + 1], xv[u0:u0 + N + 1]
        return np.linspace(0.0, float(xv[0]), N + 1), s_, np.maximum(v_, 0.0), u_, xv[u0 + N + 1:]

    kinds, joints = np.array(row_limit), np.array(row_joint)

    def bounds(shrink: dict[str, NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``lbg, ubg`` with each limit times its per-joint ``shrink`` factor."""
        hi = np.zeros(kinds.size)
        for key, bound in bound_of.items():
            rows = kinds == key
            if rows.any():
                hi[rows] = (np.asarray(bound) * shrink[key])[joints[rows]]
        return -hi, hi

    nlp = {"x": x, "f": ca.sum1(head), "g": ca.vertcat(*g)}
    return nlp, unpack, bounds, lbx, ubx
