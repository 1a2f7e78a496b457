"""The bookkeeping of one OCP solve: its tally, its IPOPT attempts, the one it returns, and its trajectory."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError
from ..robots.base import Robot
from ..status import Status
from .options import SolverOptions
from .result import CONVERGED
from .sampler import HeldControlSampler

if TYPE_CHECKING:
    import casadi as ca

    from ..trajectory import Trajectory
    from .nlp import Parts

__all__ = ["Tally", "Attempt", "Chosen", "node_trajectory"]


@dataclasses.dataclass
class Tally:
    """Wall times (s) and IPOPT iterations of one solve, summed over its IPOPT calls."""

    #: The shared NLP set-up and the IPOPT objects this solve built on demand.
    build_time: float
    solve_time: float = 0.0
    iterations: int = 0
    #: Evaluating the initial guess onto the nodes, s.
    guess_time: float = 0.0
    #: ``time.perf_counter()`` when the solve began.
    started: float = 0.0


@dataclasses.dataclass(frozen=True)
class Attempt:
    """One IPOPT solve at the target smoothing width: its raw output and unpacked variables."""

    sol: dict[str, ca.DM]
    x: NDArray[np.float64]
    parts: Parts
    #: IPOPT's return status as a :class:`cpptp.Status` (:func:`classify`).
    verdict: Status
    #: IPOPT's own return status, ``"Solve_Succeeded"``, ...
    return_status: str
    message: str
    finite: bool       # all variables finite and t_e > 0
    restart: int       # 0 for the first solve, k for the k-th tightening restart

    @property
    def converged(self) -> bool:
        return self.verdict in CONVERGED and self.finite


@dataclasses.dataclass(frozen=True)
class Chosen:
    """The attempt a solve returns, with its largest limit excess between nodes (NaN: not checked)."""

    attempt: Attempt
    excess: float = float("nan")
    where: str = ""


def node_trajectory(robot: Robot, t_nodes: NDArray[np.float64], x_nodes: NDArray[np.float64], u: NDArray[np.float64],
                    options: SolverOptions, torque_rates: NDArray[np.float64] | None = None
                    ) -> tuple[Trajectory | None, NDArray[np.float64] | None]:
    """The result's Trajectory and per-interval ``|q|`` replay gaps ``(N, n)``, rad (both None if not finite).

    ``torque_rates (N, n)``: the torque rate held on each interval, ``u`` then the torque at its start.
    """
    from ..trajectory import Trajectory

    sampler = HeldControlSampler(robot, t_nodes, x_nodes, u, max_step=options.replay_step,
                                 torque_rates=torque_rates)
    k = options.samples_per_interval
    if k:
        frac = np.arange(k + 1) / (k + 1)
        t = np.append((t_nodes[:-1, None] + frac[None, :] * np.diff(t_nodes)[:, None]).ravel(), t_nodes[-1])
    else:
        t = t_nodes
    n = robot.n_dof
    try:
        with np.errstate(all="ignore"):
            gaps = sampler.node_gaps()[:, :n]
            q, qd, qdd, tau = sampler.sample(t)
        return Trajectory(t, q, qd, qdd, tau, source="ocp", sampler=sampler, joint_names=robot.joint_names,
                          robot_name=robot.name), gaps
    except (CpptpValueError, FloatingPointError, np.linalg.LinAlgError, OverflowError):
        # the robot's dynamics diverged under these controls (e.g. a stiff model and a
        # replay step too long for RK4: lower SolverOptions.replay_step)
        return None, None
