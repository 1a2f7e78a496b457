"""Peak memory per item of the work that cpptp's size guards estimate up front.

The guards (``cpptp.memory.memory_guard``) refuse a ``grid``, an audit
``dt``, a simulation ``dt``, a TaskPath's ``grid_points``, an OCP's ``N``, an
NMPC's ``intervals`` or a closed loop's ``duration`` whose memory cannot fit;
their bytes-per-item constants must lie above what is measured here.  Prints,
for the seed arm (2 joints) and the UR5 (6 joints), tracemalloc's peak divided
by the number of items and by the number of joints, next to the constant used.
CasADi's and IPOPT's memory is not Python's: for ``ocp.solve`` (build and two
iterations) and ``NMPC`` (build and one step) each size runs in a fresh
process, and the growth of its peak RSS (``VmHWM``) between two sizes, per
interval and per cubed joint count, is printed (``--casadi``, minutes).

Then, for chains of 50, 100 and 200 revolute joints read by ``from_urdf``,
the peak resident memory (Pinocchio allocates in C++, out of tracemalloc's
sight) of ``from_urdf`` and one ``mass_matrix`` and ``rnea``, each in a fresh
process, divided by n² and n³: the joint-count guard of ``from_urdf`` uses
the cube (``PINOCCHIO_BYTES_PER_JOINT_CUBED``).

    PYTHONPATH=$PWD OMP_NUM_THREADS=1 python benchmarks/memory_estimates.py [--casadi] [--urdf-only]
"""

from __future__ import annotations

import math
import subprocess
import sys
import tracemalloc

import numpy as np

import cpptp
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load


def peak(fn) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    fn()
    _, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return top


def _held_control(robot, tr, intervals):
    """``tr``'s states at ``intervals + 1`` nodes under its mid-interval torques, held (cpptp.ocp's sampler)."""
    from cpptp.ocp.sampler import HeldControlSampler

    t = np.linspace(0.0, tr.duration, intervals + 1)
    q, qd, _, _ = tr.sampler.sample(t)
    sampler = HeldControlSampler(robot, t, np.hstack([q, qd]), tr.sampler.sample(0.5 * (t[:-1] + t[1:]))[3])
    return cpptp.Trajectory(t, q, qd, *sampler.sample(t)[2:], source="held", sampler=sampler)


def chain_urdf(n: int) -> str:
    """A URDF of ``n`` revolute joints in a chain, each link 1 kg, axes alternating z and y."""
    inertial = ('<inertial><origin xyz="0.05 0 0"/><mass value="1"/>'
                '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>')
    parts = ['<robot name="chain">', '<link name="l0"/>']
    for k in range(1, n + 1):
        axis = ("0 0 1", "0 1 0")[k % 2]
        parts.append(f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
                     f'<origin xyz="0.1 0 0"/><axis xyz="{axis}"/>'
                     '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')
        parts.append(f'<link name="l{k}">{inertial}</link>')
    return "\n".join(parts + ["</robot>"])


#: Run in a fresh process: prints the growth of the peak resident set, bytes, over
#: from_urdf plus one mass matrix and one inverse dynamics (the imports come before).
_URDF_PEAK = """
import resource, sys, tempfile, os
import numpy as np
import pinocchio
from cpptp.robots import from_urdf
sys.path.insert(0, {folder!r})
from memory_estimates import chain_urdf
n = {n}
with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "chain.urdf")
    with open(path, "w") as f:
        f.write(chain_urdf(n))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    robot = from_urdf(path, "l%d" % n)
    q = np.zeros(n)
    robot.mass_matrix(q)
    robot.rnea(q, q, q)
    print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) * 1024)
"""


def urdf_joints() -> None:
    """Peak memory of from_urdf on chains of n joints, per n² and per n³, next to the guard's constant."""
    from pathlib import Path

    from cpptp.robots.urdf_model import PINOCCHIO_BYTES_PER_JOINT_CUBED

    folder = str(Path(__file__).resolve().parent)
    print(f"{'joints':>6s} {'peak growth':>12s} {'bytes/n^2':>10s} {'bytes/n^3':>10s} {'guard/n^3':>10s}")
    for n in (50, 100, 200):
        out = subprocess.run([sys.executable, "-c", _URDF_PEAK.format(folder=folder, n=n)],
                             check=True, capture_output=True, text=True).stdout
        grown = int(out.split()[-1])
        print(f"{n:6d} {grown / 2**20:9.1f} MiB {grown / n**2:10.0f} {grown / n**3:10.1f} "
              f"{PINOCCHIO_BYTES_PER_JOINT_CUBED:10.0f}")


#: One OCP or NMPC build in a fresh process: prints its peak RSS growth, bytes.
_CASADI_CHILD = """
import sys
import numpy as np
from cpptp import mpc, ocp
from cpptp.robots import Planar2DoF, load
def hwm():
    return [int(l.split()[1]) * 1024 for l in open("/proc/self/status") if l.startswith("VmHWM:")][0]
robot_name, kind, N = sys.argv[1], sys.argv[2], int(sys.argv[3])
robot = Planar2DoF() if robot_name == "seed arm" else load("ur5")
n = robot.n_dof
base = hwm()
if kind == "nmpc":
    c = mpc.NMPC(robot, horizon=1.0, intervals=N, target=np.full(n, 0.3))
    c.reset(); c.step(np.zeros(2 * n), t=0.0)
else:
    method = {"shooting": ocp.MultipleShooting, "collocation": ocp.Collocation,
              "hermite-simpson": ocp.HermiteSimpson}[kind](N)
    ocp.solve(robot, ocp.MinimumTime(start=np.zeros(n), goal=np.full(n, 0.5)), method,
              options=ocp.SolverOptions(max_iter=2))
print(hwm() - base)
"""


def _rss_growth(label: str, kind: str, intervals: int) -> int:
    out = subprocess.run([sys.executable, "-c", _CASADI_CHILD, label, kind, str(intervals)], check=True,
                         capture_output=True, text=True)
    return int(out.stdout.split()[-1])


def casadi_estimates() -> None:
    """Peak RSS per interval of the OCP's transcriptions and the NMPC, against the guards' estimates."""
    from cpptp import ocp
    from cpptp.mpc.controller import NMPC_BYTES_FACTOR
    from cpptp.ocp.transcription import interval_bytes

    methods = {"shooting": ocp.MultipleShooting(1), "collocation": ocp.Collocation(1, implicit=True),
               "hermite-simpson": ocp.HermiteSimpson(1), "nmpc": ocp.MultipleShooting(1)}
    # the NMPC (its default Ipopt solver, the LQR terminal) on the seed arm only: on the UR5 the LQR has no
    # stabilising solution at this target, and its exact Hessian takes 1.45 GB at 10 intervals
    runs = [("seed arm", 2, kind, (100, 400)) for kind in methods] + \
        [("ur5", 6, kind, (25, 100)) for kind in ("shooting", "collocation", "hermite-simpson")]
    print(f"{'case':10s} {'work':26s} {'bytes/interval':>15s} {'/joint^3':>9s} {'guard/joint^3':>14s}")
    for label, n, kind, (small, large) in runs:
        per = (_rss_growth(label, kind, large) - _rss_growth(label, kind, small)) / (large - small)
        guard = interval_bytes(methods[kind], n) * (NMPC_BYTES_FACTOR if kind == "nmpc" else 1.0)
        print(f"{label:10s} {kind:26s} {per:15.0f} {per / n ** 3:9.0f} {guard / n ** 3:14.0f}")


def main() -> None:
    import importlib

    trajectory_module = importlib.import_module("cpptp.trajectory")
    simulate_module = importlib.import_module("cpptp.simulate")
    cases = [("seed arm", Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])),
             ("ur5", load("ur5"), JointPath([[0.0, -1.5, 1.5, -1.5, -1.5, 0.0],
                                            [1.0, -1.0, 1.0, -1.0, -1.0, 1.0]]))]
    print(f"{'case':10s} {'work':26s} {'items':>9s} {'bytes/item/joint':>17s} {'guard':>7s}")
    for label, robot, path in cases:
        n = robot.n_dof
        solve(robot, path, options=DPOptions(grid=50))          # compile the kernels outside the measurement
        for grid, levels in ((20000, None), (20000, 40)):
            options = DPOptions(grid=grid) if levels is None else DPOptions(grid=grid, energy_weight=0.3, levels=levels)
            top = peak(lambda: solve(robot, path, options))
            from cpptp import memory

            guard = memory.GRID_BYTES_PER_JOINT + memory.GRID_BYTES_PER_LEVEL * (levels or 0) / n
            print(f"{label:10s} {'cp.solve levels=' + str(levels):26s} {grid + 1:9d} "
                  f"{top / (grid + 1) / n:17.1f} {guard:7.0f}")
        _short_pieces(label, robot, path)
        tr = solve(robot, path, options=DPOptions(grid=1000)).trajectory
        dt = tr.duration / 20000
        top = peak(lambda: tr.audit(robot, dt=dt))
        print(f"{label:10s} {'Trajectory.audit':26s} {20001:9d} {top / 20001 / n:17.1f} "
              f"{trajectory_module.SAMPLE_BYTES_PER_JOINT:7.0f}")
        # a held-control motion (OCP, NMPC) of 1000 intervals: the vectorised replay's arrays
        held = _held_control(robot, tr, 1000)
        top = peak(lambda: held.audit(robot, dt=dt))
        print(f"{label:10s} {'Trajectory.audit, held':26s} {20001:9d} {top / 20001 / n:17.1f} "
              f"{trajectory_module.SAMPLE_BYTES_PER_JOINT:7.0f}")
        dt = tr.duration / 5000
        top = peak(lambda: cpptp.simulate(robot, tr, dt=dt))
        print(f"{label:10s} {'simulate':26s} {5001:9d} {top / 5001 / n:17.1f} "
              f"{simulate_module.STEP_BYTES_PER_JOINT:7.0f}")
        _task_path(label, robot)
        _closed_loop(label, robot, tr)


def _short_pieces(label, robot, path) -> None:
    """cp.solve on a path of short pieces (through the 1 ms samples of a DP motion, as
    benchmarks/cusp_path.py's paths are), per point the guard of its check between grid points
    counts (the refined grid and the dense check's 2 M + 1 points an interval) and joint."""
    from cpptp import memory
    from cpptp.cp.intervals import DENSE_SUBINTERVALS

    q = solve(robot, path, options=DPOptions(grid=300)).trajectory.resample(1e-3).q
    dense_path = JointPath(q[np.r_[True, np.any(np.diff(q, axis=0) != 0.0, axis=1)]], degree=5)
    grid = 5000
    res = solve(robot, dense_path, DPOptions(grid=grid))
    top = peak(lambda: solve(robot, dense_path, DPOptions(grid=grid)))
    # every interval of this grid overlaps a short piece: all have the dense check
    counted = res.s.size + (2 * DENSE_SUBINTERVALS + 1) * (res.s.size - 1)
    print(f"{label:10s} {'cp.solve, short pieces':26s} {counted:9d} {top / counted / robot.n_dof:17.1f} "
          f"{memory.GRID_BYTES_PER_JOINT:7.0f}")


def _task_path(label, robot) -> None:
    """TaskPath's IK continuation per grid point and joint (its poses: the tool along a straight segment)."""
    from cpptp.paths import TaskPath
    from cpptp.paths.task import GRID_POINT_BYTES_PER_JOINT

    n = robot.n_dof
    if n == 2:
        q0 = np.array([0.3, 1.2])
        poses = np.array([robot.pose(q0), [0.2, 0.6], [-0.3, 0.5], [-0.5, 0.2], [-0.4, -0.1]])
    else:
        q0 = np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0])
        poses = np.array([robot.pose(q0), robot.pose(np.array([0.6, -1.2, 1.2, -1.4, -1.5, 0.4]))])
    TaskPath(poses, robot, q0, grid_points=50)
    top = peak(lambda: TaskPath(poses, robot, q0, grid_points=4001))
    print(f"{label:10s} {'TaskPath':26s} {4001:9d} {top / 4001 / n:17.1f} {GRID_POINT_BYTES_PER_JOINT:7.0f}")


def _closed_loop(label, robot, tr) -> None:
    """What simulate_closed_loop keeps per step (a FeedForward controller, no audit): the growth 1000 -> 4000 steps."""
    from cpptp import mpc
    from cpptp.mpc.closed_loop import STEP_RECORD_BYTES, STEP_RECORD_BYTES_PER_JOINT

    n = robot.n_dof
    ff = mpc.FeedForward(tr, robot)
    runs = [peak(lambda: mpc.simulate_closed_loop(ff, robot, tr.q[0], duration=0.02 * steps, audit_dt=None,
                                                  progress=False)) for steps in (1000, 4000)]
    per = (runs[1] - runs[0]) / 3000
    print(f"{label:10s} {'simulate_closed_loop step':26s} {3000:9d} {per / n:17.1f} "
          f"{(STEP_RECORD_BYTES + STEP_RECORD_BYTES_PER_JOINT * n) / n:7.0f}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    if "--urdf-only" not in sys.argv[1:]:
        main()
        if "--casadi" in sys.argv:
            casadi_estimates()
    urdf_joints()
