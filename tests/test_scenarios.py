import numpy as np
import pytest

from mjcrowd.config import AgentConfig, ScenarioConfig
from mjcrowd.scenarios import circle_crossing, make_scenario, square_crossing

# CrowdNav's test cases 0 and 1 (seeds 1000, 1001) with 5 humans.
CASE_0 = [(-2.6626, -2.8380), (-3.6025, 0.1590), (3.7671, 0.7452), (1.8872, -3.1112), (-3.4340, 2.7513)]
CASE_1 = [(-1.6190, 3.4490), (-4.1018, 1.3870), (-2.6846, 3.3076), (-3.1461, -2.3959), (-3.5681, -0.0940)]


@pytest.mark.parametrize("case, expected", [(0, CASE_0), (1, CASE_1)])
def test_reference_cases_match_crowdnav(case, expected):
    scenario = circle_crossing(1000 + case, n_humans=5)
    np.testing.assert_allclose(scenario.human_starts, expected, atol=5e-5)
    np.testing.assert_allclose(scenario.human_goals, -scenario.human_starts)


@pytest.mark.parametrize("case, expected", [(0, CASE_0), (1, CASE_1)])
def test_more_humans_keep_the_first_five(case, expected):
    scenario = circle_crossing(1000 + case, n_humans=10)
    assert scenario.human_starts.shape == (10, 2)
    np.testing.assert_allclose(scenario.human_starts[:5], expected, atol=5e-5)


def test_robot_start_and_goal():
    scenario = circle_crossing(1000, n_humans=5)
    np.testing.assert_array_equal(scenario.robot_start, [0.0, -4.0])
    np.testing.assert_array_equal(scenario.robot_goal, [0.0, 4.0])
    assert scenario.robot_heading == pytest.approx(np.pi / 2)


def test_different_seeds_give_different_cases():
    a, b = circle_crossing(2000, 5), circle_crossing(2001, 5)
    assert not np.allclose(a.human_starts, b.human_starts)
    np.testing.assert_array_equal(circle_crossing(2000, 5).human_starts, a.human_starts)


def _min_pairwise(points):
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    return d[np.triu_indices(len(points), 1)].min()


@pytest.mark.parametrize("seed", range(1000, 1020))
def test_circle_spacing_rule(seed):
    s = circle_crossing(seed, n_humans=10)
    starts = np.vstack([s.robot_start, s.human_starts])
    goals = np.vstack([s.robot_goal, s.human_goals])
    # Each human is at least r + r + 0.2 = 0.8 m from earlier starts and goals.
    assert _min_pairwise(starts) >= 0.8 - 1e-9
    assert _min_pairwise(goals) >= 0.8 - 1e-9


@pytest.mark.parametrize("seed", range(1000, 1010))
def test_square_crossing_sides_and_spacing(seed):
    s = square_crossing(seed, n_humans=8)
    # Starts and goals on opposite sides of x = 0, inside the 10 m square.
    assert np.all(np.sign(s.human_starts[:, 0]) != np.sign(s.human_goals[:, 0]))
    assert np.all(np.abs(s.human_starts) <= 5.0) and np.all(np.abs(s.human_goals) <= 5.0)
    assert _min_pairwise(np.vstack([s.robot_start, s.human_starts])) >= 0.8 - 1e-9
    assert _min_pairwise(np.vstack([s.robot_goal, s.human_goals])) >= 0.8 - 1e-9


def test_impossible_crowd_raises_clear_error():
    with pytest.raises(ValueError, match="cannot place human .* of 60"):
        circle_crossing(1000, n_humans=60)


@pytest.mark.parametrize(
    "kwargs, field",
    [({"n_humans": 0}, "n_humans"), ({"name": "spiral"}, "scenario"), ({"circle_radius": -4.0}, "circle_radius")],
)
def test_bad_scenario_config(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ScenarioConfig(**kwargs)


def test_negative_radius_is_rejected():
    with pytest.raises(ValueError, match="radius"):
        AgentConfig(radius=-0.3)


def test_negative_seed_is_rejected():
    with pytest.raises(ValueError, match="seed"):
        make_scenario(-1)
