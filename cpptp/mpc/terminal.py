"""Terminal ingredients of the NMPC (seed 001 section 5, docs/theory.md section 8).

From the linearisation ``x⁺ ≈ x_e + A (x − x_e) + B (w − w_e)`` of the
model's one-interval map at the target (scaled torques ``w``), the discrete
LQR gain ``K`` of the stage weights ``h Q, h R``, and a terminal weight ``P``
solving the Lyapunov equation

    A_Kᵀ P A_K − P = −(1 + margin) (h Q + Kᵀ h R K),    A_K = A + B K

so that for the *linear* system ``V_f(x⁺) − V_f(x) = −(1 + margin) l(x, κ(x))``
with ``V_f = (x − x_e)ᵀ P (x − x_e)`` and ``κ(x) = w_e + K (x − x_e)``.  The
margin leaves room for the nonlinearity: the terminal region
``X_f = {V_f ≤ c}`` is the largest level set (found by halving ``c``) on
whose samples the nonlinear model meets

    V_f(F(x, κ(x))) − V_f(x) ≤ −l(x, κ(x))      and κ(x), x admissible.

:func:`check_terminal_decrease` re-checks this on fresh samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..robots.base import Robot
from .checks import MPCValueError, count, nonnegative_number, positive_number

if TYPE_CHECKING:
    import casadi as ca

    from .controller import NMPC

#: Halvings of the level ``c`` tried before the terminal region is declared empty.
MAX_LEVEL_HALVINGS = 40
#: Absolute slack of the sampled decrease condition (round-off of V_f at the target).
DECREASE_ATOL = 1e-12


@checked_keywords
@dataclass(frozen=True)
class LQRTerminal:
    """Terminal cost and region from the LQR of the linearisation at the target.

    Attributes
    ----------
    margin : float
        Extra decrease asked of the linear system (see the module docstring), > 0.
    enforce_region : bool
        Add ``x_N ∈ X_f`` as a constraint of the horizon NLP.  Off by default:
        from the seed's start, 1 s cannot bring the arm into ``X_f`` (the
        time-optimal motion takes 2.2 s), so the NLP would be infeasible.
    samples : int
        States sampled in ``X_f`` to size its level.
    seed : int
        Seed of those samples.
    """

    margin: float = 0.5
    enforce_region: bool = False
    samples: int = 2000
    seed: int = 0

    def __post_init__(self) -> None:
        positive_number("LQRTerminal.margin", self.margin)
        count("LQRTerminal.samples", self.samples, 1)
        if not isinstance(self.enforce_region, bool):
            raise MPCValueError(f"LQRTerminal.enforce_region = {self.enforce_region!r} must be a bool")


@checked_keywords
@dataclass(frozen=True)
class QuadraticTerminal:
    """A given terminal weight ``P`` (symmetric positive semidefinite), no region.

    ``QuadraticTerminal(0)`` is no terminal cost at all.
    """

    P: ArrayLike = 0.0


@checked_keywords
@dataclass(frozen=True, eq=False)
class TerminalIngredients:
    """What the NMPC uses at the end of its horizon.

    Attributes
    ----------
    P : ndarray, shape (2n, 2n)
        Terminal weight, ``V_f = (x − x_e)ᵀ P (x − x_e)``.
    K : ndarray, shape (n, 2n) or None
        LQR gain on scaled torques, ``w = w_e + K (x − x_e)`` (None for a given P).
    level : float or None
        ``c`` of the terminal region ``{V_f ≤ c}`` (None: no region).
    enforce_region : bool
        Whether the NLP constrains ``x_N`` to the region.
    A, B : ndarray or None
        Linearisation of the one-interval map at the target, ``(2n, 2n)``, ``(2n, n)``.
    """

    P: NDArray[np.float64]
    K: NDArray[np.float64] | None
    level: float | None
    enforce_region: bool
    A: NDArray[np.float64] | None = None
    B: NDArray[np.float64] | None = None


def linearise(step: ca.Function, x_e: NDArray[np.float64], u_e: NDArray[np.float64],
              control_scale: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``A = ∂F/∂x``, ``B = ∂F/∂w`` of the CasADi one-interval map ``step(x, u)`` at ``(x_e, u_e)``."""
    import casadi as ca

    x, u = ca.SX.sym("x", x_e.size), ca.SX.sym("u", u_e.size)
    out = step(x, u)
    jac = ca.Function("linearisation", [x, u], [ca.jacobian(out, x), ca.jacobian(out, u)])
    a, b = jac(x_e, u_e)
    return np.asarray(a, float), np.asarray(b, float) * np.asarray(control_scale, float)[None, :]


def _stage(dx: NDArray[np.float64], dw: NDArray[np.float64], qh: NDArray[np.float64],
           rh: NDArray[np.float64]) -> NDArray[np.float64]:
    """Discrete stage cost ``h (dxᵀ Q dx + dwᵀ R dw)`` row by row; ``qh = h Q``, ``rh = h R``."""
    return np.einsum("ki,ij,kj->k", dx, qh, dx) + np.einsum("ki,ij,kj->k", dw, rh, dw)


def lqr_ingredients(spec: LQRTerminal, step: ca.Function, x_e: NDArray[np.float64], u_e: NDArray[np.float64],
                    control_scale: NDArray[np.float64], qh: NDArray[np.float64], rh: NDArray[np.float64],
                    robot: Robot) -> TerminalIngredients:
    """Compute ``K``, ``P`` and the level ``c`` (module docstring)."""
    from scipy.linalg import solve_discrete_are, solve_discrete_lyapunov

    a, b = linearise(step, x_e, u_e, control_scale)
    try:
        p_are = solve_discrete_are(a, b, qh, rh)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise MPCValueError(f"the LQR of the linearisation at the target has no stabilising solution "
                            f"(Q too small to observe the state?): {exc}") from None
    k = -np.linalg.solve(rh + b.T @ p_are @ b, b.T @ p_are @ a)
    a_k = a + b @ k
    radius = float(np.abs(np.linalg.eigvals(a_k)).max())
    if not radius < 1.0:
        raise MPCValueError(
            f"LQR terminal ingredients: the linearised closed loop at the target has spectral radius "
            f"{radius:.6g} >= 1, so no terminal weight exists; the one-interval map is probably not a "
            "stable discretisation (stiff friction or a light joint): use more integrator steps per "
            "interval (transcription=MultipleShooting(N, 'rk4', steps=k)) or QuadraticTerminal")
    p = solve_discrete_lyapunov(a_k.T, (1.0 + spec.margin) * (qh + k.T @ rh @ k))
    p = 0.5 * (p + p.T)
    low = float(np.linalg.eigvalsh(p).min())
    if not low > 0.0:
        raise MPCValueError(f"LQR terminal ingredients: the terminal weight P is not positive definite "
                            f"(smallest eigenvalue {low:.6g}): Q does not observe every state; "
                            "give Q > 0 or use QuadraticTerminal")
    ingredients = TerminalIngredients(p, k, None, spec.enforce_region, a, b)
    level = _largest_level(ingredients, step, x_e, u_e, control_scale, qh, rh, robot, spec.samples, spec.seed)
    return TerminalIngredients(p, k, level, spec.enforce_region and level is not None, a, b)


def sample_region(P: NDArray[np.float64], level: float, x_e: NDArray[np.float64], samples: int,
                  rng: np.random.Generator) -> NDArray[np.float64]:
    """``samples`` states uniform in the ellipsoid ``{(x − x_e)ᵀ P (x − x_e) ≤ level}``, ``(samples, 2n)``."""
    dim = x_e.size
    direction = rng.standard_normal((samples, dim))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = rng.random(samples) ** (1.0 / dim)
    # x − x_e = sqrt(level) L⁻ᵀ y with P = L Lᵀ and |y| ≤ 1
    chol = np.linalg.cholesky(P)
    y = direction * radius[:, None] * np.sqrt(level)
    return x_e + np.linalg.solve(chol.T, y.T).T


@checked_keywords
@dataclass(frozen=True)
class TerminalDecreaseCheck:
    """Result of :func:`check_terminal_decrease`.

    Attributes
    ----------
    ok : bool
        Every sample meets the decrease condition and is admissible.
    worst_excess : float
        Largest ``V_f(F(x, κ)) − V_f(x) + l(x, κ)`` over the samples (≤ 0 where it holds).
    worst_state : ndarray, shape (2n,)
        The sample where it is largest.
    admissible : bool
        ``κ(x)`` within the torque limits and ``x`` within the speed limits on every sample.
    samples : int
    level : float
        The ``c`` checked.
    """

    ok: bool
    worst_excess: float
    worst_state: NDArray[np.float64]
    admissible: bool
    samples: int
    level: float


def _decrease_on(states: NDArray[np.float64], ingredients: TerminalIngredients, step: ca.Function,
                 x_e: NDArray[np.float64], u_e: NDArray[np.float64], control_scale: NDArray[np.float64],
                 qh: NDArray[np.float64], rh: NDArray[np.float64],
                 robot: Robot) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    scale = np.asarray(control_scale, float)
    w_e = u_e / scale
    dx = states - x_e
    assert ingredients.K is not None           # LQR ingredients: the callers check
    w = w_e + dx @ ingredients.K.T
    u = w * scale
    nxt = np.asarray(step.map(states.shape[0])(states.T, u.T), float).T
    p = ingredients.P
    vf = np.einsum("ki,ij,kj->k", dx, p, dx)
    vf_next = np.einsum("ki,ij,kj->k", nxt - x_e, p, nxt - x_e)
    excess = vf_next - vf + _stage(dx, w - w_e, qh, rh)
    n = robot.n_dof
    admissible = (np.all(np.abs(u) <= robot.limits.max_torque, axis=1)
                  & np.all(np.abs(states[:, n:]) <= robot.limits.max_joint_speed, axis=1))
    return excess, admissible


def _largest_level(ingredients: TerminalIngredients, step: ca.Function, x_e: NDArray[np.float64],
                   u_e: NDArray[np.float64], control_scale: NDArray[np.float64], qh: NDArray[np.float64],
                   rh: NDArray[np.float64], robot: Robot, samples: int, seed: int) -> float | None:
    # Start from the largest level on which the LQR's torques and the speeds stay in their
    # limits (max of a linear function over an ellipsoid), then halve until the samples pass.
    p_inv = np.linalg.inv(ingredients.P)
    n = robot.n_dof
    scale = np.asarray(control_scale, float)
    room = robot.limits.max_torque / scale - np.abs(u_e / scale)
    if np.any(room <= 0):
        return None
    k = ingredients.K
    assert k is not None                       # LQR ingredients carry their gain
    level_u = np.min(room ** 2 / np.einsum("ij,jk,ik->i", k, p_inv, k))
    level_v = np.min(robot.limits.max_joint_speed ** 2 / np.diag(p_inv)[n:])
    level = float(min(level_u, level_v))
    rng = np.random.default_rng(seed)
    for _ in range(MAX_LEVEL_HALVINGS):
        states = sample_region(ingredients.P, level, x_e, samples, rng)
        excess, admissible = _decrease_on(states, ingredients, step, x_e, u_e, control_scale, qh, rh, robot)
        if np.all(excess <= DECREASE_ATOL) and np.all(admissible):
            return level
        level *= 0.5
    return None


@checked_keywords
def check_terminal_decrease(controller: NMPC, samples: int = 2000, seed: int = 1,
                            level: float | None = None) -> TerminalDecreaseCheck:
    """Check ``V_f(F(x, κ(x))) − V_f(x) ≤ −l(x, κ(x))`` on states sampled in the terminal region.

    Parameters
    ----------
    controller : NMPC
        A controller built with :class:`LQRTerminal` (it has ``K`` and a level).
    samples : int
        Number of states, uniform in ``{V_f ≤ c}``.
    seed : int
        Seed of the samples (use another than the one that sized ``c``).
    level : float, optional
        Check another level than the controller's ``c`` (a larger one should fail).

    Returns
    -------
    TerminalDecreaseCheck
    """
    ing = controller.terminal_ingredients
    if ing.K is None:
        raise MPCValueError("check_terminal_decrease needs a controller built with LQRTerminal (no gain K)")
    c = ing.level if level is None else positive_number("level", level)
    if c is None:
        raise MPCValueError("the controller's terminal region is empty (no level c passed the sampled check)")
    count("samples", samples, 1)
    nonnegative_number("seed", seed)
    rng = np.random.default_rng(int(seed))
    x_e, u_e = controller.terminal_state, controller.terminal_torque
    qh, rh = controller.stage_weights
    states = sample_region(ing.P, c, x_e, samples, rng)
    excess, admissible = _decrease_on(states, ing, controller.nlp.step, x_e, u_e, controller.control_scale,
                                      qh, rh, controller.model)
    i = int(np.argmax(excess))
    ok = bool(np.all(excess <= DECREASE_ATOL) and np.all(admissible))
    return TerminalDecreaseCheck(ok, float(excess[i]), states[i].copy(), bool(np.all(admissible)), samples, c)
