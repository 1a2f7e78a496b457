"""The between-node refinement's bounds at the interval ends (cpptp.ocp.refine, no IPOPT)."""

import numpy as np
import pytest

pytest.importorskip("casadi")

from cpptp.ocp.refine import ENDS, LimitRows, tighten  # noqa: E402

TOL = 1e-7
A_MAX = np.array([40.0, 60.0])     # rad/s², also the variables' scale here


def _case():
    """Two joints, two intervals; per interval and joint the variables (start, end, inner point)."""
    index = np.arange(12).reshape(2, 2, 3)
    row = LimitRows("acceleration", np.zeros(2), A_MAX, index, "lbx", "ubx", A_MAX)
    bounds = {"lbx": -np.ones(12), "ubx": np.ones(12)}
    nlp = np.zeros((2, 2, 3))                      # the NLP's accelerations, rad/s²
    nlp[0, 0] = [-39.534, -20.0, -30.0]
    nlp[0, 1] = [10.0, 50.0, 20.0]
    nlp[1, 0] = [10.0, 5.0, 8.0]
    nlp[1, 1] = [0.5 * 60.0, -10.0, 0.0]
    bounds["lbx"][index[1, 1, 0]] = bounds["ubx"][index[1, 1, 0]] = 0.5    # a fixed variable
    starts, ends = nlp[:, :, 0].copy(), nlp[:, :, 1].copy()
    starts[0, 0] = -40.02          # Coulomb friction: the replay passes the limit where the NLP does not
    ends[0, 1] = 50.3              # ... or comes closer to it
    starts[1, 0] += 1e-9           # round-off only
    starts[1, 1] += 3.0            # on a fixed variable
    replay = np.concatenate([starts[:, :, None], ends[:, :, None], nlp[:, :, 2:]], axis=2)
    extremes = {"acceleration": (replay.max(axis=2), replay.min(axis=2)), ENDS: (starts, ends)}
    values = {"lbx": (nlp / A_MAX[None, :, None]).ravel()}    # index[i, k, j] = 6 i + 3 k + j
    return row, bounds, extremes, values, index


def test_end_bounds_move_by_what_the_nlp_misses_there():
    row, bounds, extremes, values, index = _case()
    before = {k: v.copy() for k, v in bounds.items()}
    assert tighten([row], bounds, extremes, TOL, values)
    lo = (bounds["lbx"].reshape(2, 2, 3) * A_MAX[None, :, None])
    hi = (bounds["ubx"].reshape(2, 2, 3) * A_MAX[None, :, None])
    # the start of interval 0, joint 0: the NLP's bound moved by the replay's 0.486 rad/s² offset,
    # so that the replay is held at the limit, with no excess margin on top
    assert lo[0, 0, 0] == pytest.approx(-40.0 * (1 - TOL) + 0.486, abs=1e-12)
    assert hi[0, 0, 0] == 40.0
    # the excess there still tightens that interval's other variables of the joint, as before
    assert lo[0, 0, 2] == pytest.approx(-40.0 + 2 * (40.02 - 40.0 * (1 + TOL)) + TOL * 40.0, abs=1e-12)
    # the end of interval 0, joint 1: toward the replay's side only
    assert hi[0, 1, 1] == pytest.approx(60.0 * (1 - TOL) - 0.3, abs=1e-12)
    assert lo[0, 1, 1] == -60.0
    # agreement to round-off and fixed variables: untouched
    for i, k, j in ((1, 0, 0), (1, 1, 0), (1, 0, 1), (1, 1, 1)):
        for key in ("lbx", "ubx"):
            assert bounds[key][index[i, k, j]] == before[key][index[i, k, j]], (i, k, j, key)


def test_without_the_nlp_values_only_the_excess_tightens():
    row, bounds, extremes, _, index = _case()
    assert tighten([row], bounds, extremes, TOL)
    lo = bounds["lbx"].reshape(2, 2, 3) * A_MAX[None, :, None]
    delta = 2 * (40.02 - 40.0 * (1 + TOL)) + TOL * 40.0
    assert lo[0, 0, 0] == pytest.approx(-40.0 + delta, abs=1e-12)
    assert bounds["ubx"][index[0, 1, 1]] == 1.0
