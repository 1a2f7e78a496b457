"""The robots' symbolic rigid-body terms (cpptp.robots.symbolic) and cpptp.ocp's CasADi dynamics built on
them, against the robots' own numbers (and Pinocchio's)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

ca = pytest.importorskip("casadi")
pin = pytest.importorskip("pinocchio")

from cpptp.ocp import symbolic_dynamics  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402
from cpptp.robots.limits import Friction  # noqa: E402

TOL = 1e-9


def _states(rng, n, k=25, speed=2.0):
    for _ in range(k):
        yield (rng.uniform(-np.pi, np.pi, n), speed * rng.normal(size=n), rng.normal(size=n),
               50.0 * rng.normal(size=n))


def _np(x):
    return np.asarray(x, dtype=float).squeeze()


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


@pytest.mark.parametrize("params", [
    {},                                        # seed 001's values (b2 = 2 b4)
    dict(b1=180.0, b2=45.0),                   # the model-error plant (b2 != 2 b4)
    dict(b1=150.0, b2=17.0, b3=11.0, b4=31.0, b5=60.0, g1=300.0, g2=-80.0),
])
def test_planar_closed_form_matches_robot(params):
    robot = Planar2DoF(**params)
    dyn = symbolic_dynamics(robot)
    assert dyn.source == "closed-form planar"
    rng = np.random.default_rng(1)
    for q, v, a, tau in _states(rng, 2):
        assert _rel(_np(dyn.mass_matrix(q)), robot.mass_matrix(q)) < TOL
        bias = robot.coriolis_matrix(q, v) @ v + robot.gravity(q)
        assert _rel(_np(dyn.bias(q, v)), bias) < TOL
        assert _rel(_np(dyn.inverse_dynamics(q, v, a)), robot.rnea(q, v, a)) < TOL
        assert _rel(_np(dyn.forward_dynamics(q, v, tau)), robot.forward_dynamics(q, v, tau)) < TOL


def _pinocchio_robot(model):
    """A minimal stand-in for PinocchioRobot: only what symbolic_dynamics reads."""

    class _R:
        pass

    r = _R()
    r.model, r.n_dof, r.friction = model, model.nv, Friction.create(model.nv)
    return r


def _odd_model():
    """A tree with unaligned revolute and prismatic joints, armature and non-default gravity."""
    model = pin.Model()
    rng = np.random.default_rng(3)

    def inertia():
        a = rng.normal(size=(3, 3))
        return pin.Inertia(float(rng.uniform(0.5, 3.0)), rng.normal(size=3) * 0.1, a @ a.T + 0.1 * np.eye(3))

    def placement():
        return pin.SE3(pin.rpy.rpyToMatrix(*rng.normal(size=3)), rng.normal(size=3) * 0.3)

    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    j1 = model.addJoint(0, pin.JointModelRevoluteUnaligned(axis), placement(), "j1")
    model.appendBodyToJoint(j1, inertia(), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelPY(), placement(), "j2")
    model.appendBodyToJoint(j2, inertia(), pin.SE3.Identity())
    j3 = model.addJoint(j1, pin.JointModelRX(), placement(), "j3")   # a branch: tree, not chain
    model.appendBodyToJoint(j3, inertia(), pin.SE3.Identity())
    j4 = model.addJoint(j3, pin.JointModelPrismaticUnaligned(axis[::-1].copy()), placement(), "j4")
    model.appendBodyToJoint(j4, inertia(), pin.SE3.Identity())
    model.armature = np.array([0.2, 0.0, 0.7, 0.05])
    model.gravity.linear = np.array([0.5, -1.0, -9.7])
    return model


def _ur5_model():
    from cpptp.robots import load

    return load("ur5", gear_ratio=101.0, rotor_inertia=(3e-5, 3e-5, 3e-5, 1e-5, 1e-5, 1e-5)).model


@pytest.mark.parametrize("make", [_ur5_model, pin.buildSampleModelManipulator, _odd_model],
                         ids=["ur5-armature", "pinocchio-sample", "tree-unaligned-prismatic"])
def test_casadi_rnea_matches_pinocchio(make):
    model = make()
    data = model.createData()
    dyn = symbolic_dynamics(_pinocchio_robot(model))
    assert dyn.source.startswith("casadi rnea")
    rng = np.random.default_rng(7)
    for q, v, a, tau in _states(rng, model.nv):
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        assert _rel(_np(dyn.mass_matrix(q)), m) < TOL
        assert _rel(_np(dyn.bias(q, v)), pin.nonLinearEffects(model, data, q, v)) < TOL
        assert _rel(_np(dyn.inverse_dynamics(q, v, a)), pin.rnea(model, data, q, v, a)) < TOL
        assert _rel(_np(dyn.forward_dynamics(q, v, tau)), pin.aba(model, data, q, v, tau)) < TOL


def test_ur5_robot_with_friction_matches_its_own_rnea_away_from_zero_speed():
    from cpptp.robots import load

    robot = load("ur5", gear_ratio=101.0, rotor_inertia=1e-5)
    eps = 0.01
    dyn = symbolic_dynamics(robot, coulomb_epsilon=eps)
    rng = np.random.default_rng(11)
    for q, v, a, tau in _states(rng, 6):
        v = np.sign(v) * np.maximum(np.abs(v), 20 * eps)      # tanh(20) = 1 - 8e-18
        assert _rel(_np(dyn.inverse_dynamics(q, v, a)), robot.rnea(q, v, a)) < TOL
        assert _rel(_np(dyn.forward_dynamics(q, v, tau)), robot.forward_dynamics(q, v, tau)) < TOL


def test_coulomb_smoothing_error_bound():
    """|r tanh(v/eps) - r sign(v)| <= 2 r exp(-2|v|/eps): what the smoothing costs, per joint."""
    robot = Planar2DoF(viscous=(3.0, 1.0), coulomb=(20.0, 8.0))
    for eps in (0.2, 0.05, 0.01):
        dyn = symbolic_dynamics(robot, coulomb_epsilon=eps)
        for v1 in np.r_[-np.geomspace(1e-4, 2.0, 30), np.geomspace(1e-4, 2.0, 30)]:
            v = np.array([v1, -0.5 * v1])
            err = np.abs(_np(dyn.friction(v)) - robot.friction_torque(v))
            bound = 2 * robot.friction.coulomb * np.exp(-2 * np.abs(v) / eps)
            assert np.all(err <= bound + 1e-12)
        assert np.allclose(_np(dyn.friction(np.zeros(2))), 0.0)


def test_unsupported_robot_and_bad_epsilon():
    from cpptp.errors import CpptpValueError

    with pytest.raises(CpptpValueError, match="coulomb_epsilon"):
        symbolic_dynamics(Planar2DoF(), coulomb_epsilon=0.0)
    with pytest.raises(CpptpValueError, match="no symbolic dynamics"):
        symbolic_dynamics(object())


def test_import_cpptp_does_not_import_casadi():
    code = "import sys, cpptp, cpptp.robots; assert 'casadi' not in sys.modules, 'casadi imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_robots_build_their_symbolic_terms_without_the_optimal_control_package():
    code = ("import sys, casadi as ca\n"
            "from cpptp.robots import Planar2DoF, load\n"
            "for robot in (Planar2DoF(), load('ur5')):\n"
            "    q, v = ca.SX.sym('q', robot.n_dof), ca.SX.sym('v', robot.n_dof)\n"
            "    terms = robot.symbolic_rigid_terms(q, v)\n"
            "    assert terms.mass.shape == (robot.n_dof, robot.n_dof), terms.mass.shape\n"
            "loaded = sorted(m for m in sys.modules if m.startswith('cpptp.ocp'))\n"
            "assert not loaded, loaded\n")
    subprocess.run([sys.executable, "-c", code], check=True)


class _ScaledArm(Planar2DoF):
    """A robot of its own class that hands over symbolic terms through the Robot interface."""

    def symbolic_rigid_terms(self, q, v):
        base = super().symbolic_rigid_terms(q, v)
        return type(base)(2.0 * base.mass, 2.0 * base.bias, None, "scaled planar")


def test_robots_supply_their_own_symbolic_dynamics():
    """ocp asks the robot (symbolic_rigid_terms) rather than its class: a subclass's terms are used."""
    from cpptp.errors import CpptpValueError
    from cpptp.ocp.options import Hessian, SolverOptions
    from cpptp.robots.base import Robot

    arm = _ScaledArm()
    dyn = symbolic_dynamics(arm)
    assert dyn.source == "scaled planar"
    q, v, a = np.array([0.3, -1.1]), np.array([0.7, -0.2]), np.array([1.5, 2.0])
    assert _rel(_np(dyn.inverse_dynamics(q, v, a)), 2.0 * arm.rnea(q, v, a)) < TOL

    class _NoSymbolic(Planar2DoF):
        symbolic_rigid_terms = Robot.symbolic_rigid_terms
        has_closed_form_dynamics = False

    with pytest.raises(CpptpValueError, match="_NoSymbolic does not implement symbolic_rigid_terms"):
        symbolic_dynamics(_NoSymbolic())
    # the Hessian follows what the robot says of its dynamics, not its class
    assert SolverOptions().resolved(Planar2DoF())[0] is Hessian.EXACT
    assert SolverOptions().resolved(_NoSymbolic())[0] is Hessian.LIMITED_MEMORY
