"""Where an OCP build spends its time, on the UR5 and the Panda (``bench_ocp.py --build``).

For each robot (collocation, N = 50, minimum time, rest to rest; the UR5 on
the near-singularity task of ``_ur5_tasks.py``, the Panda on a joint move of
0.6 to 1.2 rad) prints, one run each, in this order:

* the robot's CasADi functions (``ocp.symbolic_dynamics``) and the NLP's MX
  graph (``ocp.nlp.build``);
* the IPOPT solver objects one ``PreparedOCP`` can need (first solve, guess
  warm start, multiplier warm start), each built as before issue 18
  (``ca.nlpsol`` on the MX graph, ``nlp_grad`` included) and as now
  (``IpoptObjects``: no ``nlp_grad``, the later objects on the first one's
  functions);
* a disk cache tried: the functions a later object takes (expanded oracle,
  ``grad_f``, ``jac_g``, ``hess_lag`` where exact) saved with CasADi's
  serialiser and the object built from the file, against building them;
  and the robot's functions loaded from a file against building them;
* ``prepare`` and one ``solve`` from the default guess, with the objects
  of before and with those of now (``--no-solve`` skips the solves: minutes
  on the Panda).
"""

from __future__ import annotations

import os
import tempfile
import time

import casadi as ca
import numpy as np

from cpptp import ocp
from cpptp.ocp.ipopt_objects import SHARED_FUNCTIONS, IpoptObjects
from cpptp.ocp.nlp import build
from cpptp.ocp.options import GUESS_WARM_START
from cpptp.ocp.solver import MULTIPLIER_WARM_START
from cpptp.ocp.stop_callback import with_stop_callback
from cpptp.robots import load

#: The Panda's rest-to-rest move, rad: from a bent pose, every joint by 0.6 to 1.2 rad.
PANDA_START = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8])
PANDA_GOAL = np.array([1.0, 0.2, 0.6, -1.2, 0.6, 2.1, -0.4])


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _object_options(robot, options):
    """The three objects' nlpsol options, as ``PreparedOCP`` makes them."""
    base = with_stop_callback(options.casadi_options(robot))
    guess = {**base, **{k: v for k, v in GUESS_WARM_START.items() if k not in base}}
    return [("ocp", base), ("ocp_guess", guess), ("ocp_warm", {**base, **MULTIPLIER_WARM_START})]


def _disk_trial(objects_first, options, folder):
    """Save the later objects' functions to a file, build an object from it: (save s, MB, load + build s)."""
    oracle = objects_first.oracle()
    functions = {opt: objects_first.get_function(name) for opt, name in SHARED_FUNCTIONS.items()
                 if objects_first.has_function(name)}
    path = os.path.join(folder, "nlp.casadi")
    serializer = ca.FileSerializer(path)
    t0 = time.perf_counter()
    serializer.pack(oracle)
    for option in sorted(functions):
        serializer.pack(functions[option])
    del serializer                     # flushes and closes the file
    save = time.perf_counter() - t0
    size = os.path.getsize(path) / 1e6
    t0 = time.perf_counter()
    reader = ca.FileDeserializer(path)
    loaded_oracle = reader.unpack()
    loaded = {option: reader.unpack() for option in sorted(functions)}
    ca.nlpsol("from_file", "ipopt", loaded_oracle, {**options, "no_nlp_grad": True, "calc_lam_p": False, **loaded})
    return save, size, time.perf_counter() - t0


def _robot_functions_trial(robot, folder):
    """The robot's CasADi functions built, and loaded from a file: (build s, load s)."""
    dyn, built = _timed(lambda: ocp.symbolic_dynamics(robot))
    functions = [dyn.mass_matrix, dyn.bias, dyn.friction, dyn.inverse_dynamics, dyn.forward_dynamics, dyn.ode,
                 dyn.inverse_dynamics_eps, dyn.forward_dynamics_eps, dyn.ode_eps]
    path = os.path.join(folder, "robot.casadi")
    serializer = ca.FileSerializer(path)
    for f in functions:
        serializer.pack(f)
    del serializer
    t0 = time.perf_counter()
    reader = ca.FileDeserializer(path)
    for _ in functions:
        reader.unpack()
    return built, time.perf_counter() - t0


def build_times(solve: bool = True) -> None:
    from _ur5_tasks import NEAR_SINGULARITY

    cases = [("UR5", load("ur5"), NEAR_SINGULARITY.start, NEAR_SINGULARITY.goal),
             ("Panda", load("panda"), PANDA_START, PANDA_GOAL)]
    print(f"load average {os.getloadavg()[0]:.1f}; casadi {ca.__version__}; collocation N = 50, minimum time")
    for name, robot, start, goal in cases:
        # implicit: what PreparedOCP resolves the default to for more than 2 joints
        problem, method = ocp.MinimumTime(start=start, goal=goal), ocp.Collocation(N=50, implicit=True)
        options = ocp.SolverOptions()
        dyn, t_dyn = _timed(lambda: ocp.symbolic_dynamics(robot, options.coulomb_epsilon))
        nlp, t_nlp = _timed(lambda: build(robot, dyn, problem.terms(robot), method, None))
        print(f"\n{name}: {robot.n_dof} joints, {nlp.lbx.size} variables, {nlp.lbg.size} constraints; "
              f"hessian {options.resolved(robot)[0].value}")
        print(f"  symbolic dynamics {t_dyn:7.3f} s   NLP graph {t_nlp:7.3f} s")
        objects = IpoptObjects(nlp.nlp)
        (label, opts), *later = _object_options(robot, options)
        first, t_now = _timed(lambda: objects.solver(label, opts))
        t_before = _timed(lambda: ca.nlpsol(label, "ipopt", nlp.nlp, opts))[1]
        before, now = [t_before], [t_now]
        print(f"  first object ({label}): before {t_before:7.2f} s   now {t_now:7.2f} s (without nlp_grad)")
        for label, opts in later:
            t_before = _timed(lambda: ca.nlpsol(label, "ipopt", nlp.nlp, opts))[1]
            t_now = _timed(lambda: objects.solver(label, opts))[1]
            before.append(t_before)
            now.append(t_now)
            print(f"  later object ({label}): before {t_before:7.2f} s   now {t_now:7.2f} s (the first's functions)")
        print(f"  all three objects: before {sum(before):7.2f} s   now {sum(now):7.2f} s "
              f"({sum(before) / sum(now):.1f} x)")
        with tempfile.TemporaryDirectory() as folder:
            save, size, from_file = _disk_trial(first, _object_options(robot, options)[0][1], folder)
            print(f"  disk cache tried: save {save:6.2f} s, {size:6.0f} MB; an object from the file "
                  f"{from_file:6.2f} s against {now[0]:6.2f} s built")
            built, loaded = _robot_functions_trial(robot, folder)
            print(f"  robot functions: built {built:6.3f} s, loaded from a file {loaded:6.3f} s")
        for when, patch in (("before", True), ("now", False)):
            _prepare_and_solve(robot, problem, method, when, patch, solve)


def _fresh_object(self, name, options):
    """An IPOPT object as before issue 18: ``ca.nlpsol`` on the MX graph, its own derivatives and nlp_grad."""
    return ca.nlpsol(name, "ipopt", self._nlp, options)


def _prepare_and_solve(robot, problem, method, when, before, solve):
    """``prepare`` and one solve from the default guess, with the objects of ``when``."""
    shared = IpoptObjects.solver
    if before:
        IpoptObjects.solver = _fresh_object
    try:
        prepared, t_prep = _timed(lambda: ocp.prepare(robot, problem, method))
        line = f"  {when:6s}: ocp.prepare {t_prep:6.2f} s"
        if solve:
            res = prepared.solve()
            t = res.timing
            line += (f"; first solve {res.status.value}, t_e {res.duration:.5f} s, {res.iterations} iterations, "
                     f"{res.refinements} restarts; build {t.build:.2f} s (later objects included), "
                     f"solve {t.solve:.2f} s, total {t.total:.2f} s")
        print(line)
    finally:
        IpoptObjects.solver = shared
