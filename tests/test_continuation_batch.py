"""The batched IK continuation of TaskPath (paths/batched_continuation.py) against the step-by-step one
(paths/continuation.py)."""

import ast
import re

import numpy as np
import pytest

from cpptp.errors import CpptpValueError, PathError
from cpptp.paths import Batched, ContinuationScheme, StepByStep, TaskPath, batched_continuation
from cpptp.paths.batched_continuation import quintic_hermite
from cpptp.robots import Planar2DoF, load

QA = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
QB = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])


def build(monkeypatch, batched, *args, **kwargs):
    kwargs.setdefault("continuation", Batched() if batched else StepByStep())
    with monkeypatch.context() as m:
        calls = []
        real = batched_continuation.BatchedSteps.accept

        def counted(self, *a):
            taken = real(self, *a)
            calls.append(taken)
            return taken

        m.setattr(batched_continuation.BatchedSteps, "accept", counted)
        return TaskPath(*args, **kwargs), calls


def ur5_poses(offset):
    ur5 = load("ur5")
    poses = np.linspace(ur5.pose(QA), ur5.pose(QB), 4)
    poses[1:3, :3] += offset
    return ur5, poses


@pytest.mark.parametrize("offset, grid_points, batched_share", [(0.0, 301, 0.9), ((0.03, -0.05, 0.04), 301, 0.9),
                                                                (0.0, 1001, 0.9), ((0.1, 0.1, -0.1), 40, 0.3)])
def test_batched_continuation_gives_the_step_by_step_nodes(monkeypatch, offset, grid_points, batched_share):
    ur5, poses = ur5_poses(offset)
    one, _ = build(monkeypatch, False, poses, ur5, QA, grid_points=grid_points)
    many, calls = build(monkeypatch, True, poses, ur5, QA, grid_points=grid_points)
    assert sum(calls) > batched_share * grid_points     # the batch did take (most of) the steps
    assert np.array_equal(many.s_grid, one.s_grid)
    # the batched steps start Newton within PREDICTION_MATCH_TOL of the step-by-step start
    assert np.abs(many.q_grid - one.q_grid).max() < 1e-12
    assert np.abs(many._dq_grid - one._dq_grid).max() < 1e-11 * max(1.0, np.abs(one._dq_grid).max())
    assert np.abs(many._ddq_grid - one._ddq_grid).max() < 1e-10 * max(1.0, np.abs(one._ddq_grid).max())
    s = np.linspace(0.0, 1.0, 777)
    for a, b in zip(many.evaluate(s), one.evaluate(s)):
        assert np.abs(a - b).max() < 1e-10 * max(1.0, np.abs(b).max())


def test_batched_continuation_hands_the_refined_steps_back(monkeypatch):
    # a coarse grid on a fast path: steps are halved, which only the step-by-step part does
    planar = Planar2DoF()
    q0 = np.array([0.3, 1.2])
    poses = np.array([planar.pose(q0), [0.2, 0.6], [-0.3, 0.5], [-0.5, 0.2], [-0.4, -0.1]])
    one, _ = build(monkeypatch, False, poses, planar, q0, grid_points=100, max_joint_step=0.03)
    many, calls = build(monkeypatch, True, poses, planar, q0, grid_points=100, max_joint_step=0.03)
    assert len(one.s_grid) > 100                    # refined
    assert np.array_equal(many.s_grid, one.s_grid)
    assert np.abs(many.q_grid - one.q_grid).max() < 1e-13
    assert 0 in calls and sum(calls) > 0            # batch steps taken, and refused ones taken step by step


@pytest.mark.parametrize("case", ["unreachable", "singular_end", "singular_between", "ur5_unreachable"])
def test_batched_continuation_raises_the_step_by_step_error(monkeypatch, case):
    planar = Planar2DoF()
    if case == "unreachable":
        q0 = np.array([0.3, 1.2])
        args = (np.array([planar.pose(q0), [1.2, 0.0]]), planar, q0)
    elif case == "singular_end":
        args = ([[0.5, 0.0], [1.0, 0.0]], planar, planar.inverse_kinematics([0.5, 0.0]))
    elif case == "singular_between":
        args = ([[-0.3, 0.0], [0.3, 0.0]], planar, planar.inverse_kinematics([-0.3, 0.0]))
    else:
        ur5 = load("ur5")
        far = ur5.pose(QA)
        far[:3] = [2.0, 0.0, 0.3]
        args = ([ur5.pose(QA), far], ur5, QA)
    messages = []
    for batched in (False, True):
        with pytest.raises(PathError) as exc:
            build(monkeypatch, batched, *args, grid_points=200)
        messages.append(str(exc.value))
    assert messages[0] == messages[1]


def test_quintic_hermite_reproduces_a_quintic_and_its_derivatives():
    rng = np.random.default_rng(0)
    c = rng.normal(size=(6, 2))

    def poly(s, d):
        out = np.zeros((len(s), 2))
        for k in range(d, 6):
            f = np.prod(np.arange(k - d + 1, k + 1)) if d else 1.0
            out += f * np.outer(s ** (k - d), c[k])
        return out

    nodes = np.array([0.0, 0.3, 0.35, 1.0])
    s = np.linspace(0.0, 1.0, 101)
    got = quintic_hermite(nodes, poly(nodes, 0), poly(nodes, 1), poly(nodes, 2), s)
    for d in range(3):
        assert np.abs(got[d] - poly(s, d)).max() < 1e-11
    at_nodes = quintic_hermite(nodes, poly(nodes, 0), poly(nodes, 1), poly(nodes, 2), nodes[:-1])
    assert np.array_equal(at_nodes[0], poly(nodes, 0)[:-1])


def test_the_default_is_step_by_step_and_the_search_paths_are_batched(monkeypatch):
    from cpptp.ptp import TaskSpaceVariables

    ur5, poses = ur5_poses(0.0)
    assert TaskPath(poses, ur5, QA).continuation == StepByStep()
    variables = TaskSpaceVariables(poses, ur5, QA)
    assert variables.path(variables.initial).continuation == StepByStep()
    assert variables.path_for_grid(variables.initial, 300).continuation == Batched()
    chosen = TaskSpaceVariables(poses, ur5, QA, path_options={"continuation": StepByStep()})
    assert chosen.path_for_grid(chosen.initial, 300).continuation == StepByStep()
    with pytest.raises(CpptpValueError, match=r"continuation must be a ContinuationScheme \(cpptp.paths.StepByStep\(\) "
                                              r"or cpptp.paths.Batched\(\)\), got 'batched' \(a str\)"):
        TaskPath(poses, ur5, QA, continuation="batched")


def test_a_scheme_of_ones_own_walks_the_grid():
    """TaskPath asks its scheme to walk the grid: a scheme of one's own is used, and gets the start node."""
    planar = Planar2DoF()
    q0 = np.array([0.3, 1.2])
    poses = np.array([planar.pose(q0), [0.2, 0.6], [-0.3, 0.5]])
    seen = []

    class Recorded(ContinuationScheme):
        def follow(self, path, grid, arrays, on_grid, nodes):
            seen.append((len(grid), list(nodes.s)))
            StepByStep().follow(path, grid, arrays, on_grid, nodes)

    own = TaskPath(poses, planar, q0, grid_points=50, continuation=Recorded())
    assert seen == [(50, [0.0])]
    reference = TaskPath(poses, planar, q0, grid_points=50)
    assert np.array_equal(own.s_grid, reference.s_grid) and np.array_equal(own.q_grid, reference.q_grid)


def test_batched_coarse_stride(monkeypatch):
    """Another power-of-2 stride gives the step-by-step nodes too; other strides are refused."""
    ur5, poses = ur5_poses((0.03, -0.05, 0.04))
    one, _ = build(monkeypatch, False, poses, ur5, QA, grid_points=301)
    many, calls = build(monkeypatch, True, poses, ur5, QA, grid_points=301, continuation=Batched(coarse_stride=4))
    assert sum(calls) > 0.9 * 301
    assert np.array_equal(many.s_grid, one.s_grid)
    assert np.abs(many.q_grid - one.q_grid).max() < 1e-12
    assert Batched() == Batched(coarse_stride=batched_continuation.COARSE_STRIDE)
    for bad, text in ((6, "coarse_stride = 6 must be a power of 2"), (1, "coarse_stride = 1 must be an integer >= 2"),
                      (8.0, "coarse_stride = 8.0 must be an integer")):
        with pytest.raises(CpptpValueError, match=re.escape(text)):
            Batched(coarse_stride=bad)


def test_a_singular_grid_point_inside_a_built_batch_raises_the_step_by_step_error(monkeypatch):
    """The coarse pass succeeds and a fine grid point between its nodes is the singular one:
    the batch is built and the error is the step-by-step continuation's, at the same point, with
    the same values, and its configuration ``q`` within the nodes' agreement (1e-12 rad)."""
    planar = Planar2DoF()
    q0 = np.array([0.2, 1.5])
    start = planar.pose(q0)
    near_stretched = np.array([0.0, 0.93])            # the arm's reach is 1 m: close to full extension
    poses = np.array([start, 0.5 * (start + near_stretched), near_stretched, [-0.4, 0.5]])
    free = TaskPath(poses, planar, q0, grid_points=200)
    # one ulp above the smallest singular value over the grid points: that point alone is refused
    smallest = min(np.linalg.svd(planar.jacobian(q)[:2], compute_uv=False)[-1] for q in free.q_grid)
    tolerance = np.nextafter(smallest, np.inf)
    built = []
    real_build = batched_continuation.BatchedSteps.build.__func__

    def counted_build(cls, *args, **kwargs):
        steps = real_build(cls, *args, **kwargs)
        built.append(steps is not None)
        return steps

    monkeypatch.setattr(batched_continuation.BatchedSteps, "build", classmethod(counted_build))
    messages = []
    for scheme in (StepByStep(), Batched()):
        with pytest.raises(PathError, match="singular Jacobian") as exc:
            TaskPath(poses, planar, q0, grid_points=200, singular_tolerance=tolerance, continuation=scheme)
        messages.append(str(exc.value))
    assert built == [True]
    (text_step, q_step), (text_batch, q_batch) = (m.split(", q = ") for m in messages)
    assert text_step == text_batch
    np.testing.assert_allclose(ast.literal_eval(q_batch), ast.literal_eval(q_step), rtol=0.0, atol=1e-12)
