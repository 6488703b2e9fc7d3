"""Scenario families: the shipped files, their seeded cases, and clear errors for bad files."""

import json

import numpy as np
import pytest

from mjcrowd.cli import main
from mjcrowd.config import SCENE_FAMILIES
from mjcrowd.env.crowdnav import CrowdNavEnv
from mjcrowd.scenes import SCENES_DIR, ScenarioFileError, draw_case, load_family, parse_family
from mjcrowd.scenes.family import draw_obstacles

MINIMAL = """
name = "hall"
[robot]
start = [0.0, -3.0]
goal = [0.0, 3.0]
[[walls]]
points = [[-4.0, 1.0], [-1.0, 1.0]]
[[pillars]]
centre = [2.0, 0.0]
radius = 0.3
jitter = 0.5
[[flows]]
start = { x = [-3.0, 3.0], y = [1.5, 3.5] }
goal = { x = [-3.0, 3.0], y = [-3.5, -1.5] }
"""


def test_every_shipped_family_is_a_file_of_the_package():
    assert sorted(p.stem for p in SCENES_DIR.glob("*.toml")) == sorted(SCENE_FAMILIES)


@pytest.mark.parametrize("name", SCENE_FAMILIES)
def test_shipped_family_cases_are_seeded_feasible_and_clear_of_walls(name):
    family = load_family(name)
    n = max(family.n_humans, 10)
    for seed in (0, 99, 1000, 1499):  # both ends of the validation and test splits
        case = draw_case(family, seed, n)
        again = draw_case(family, seed, n)
        np.testing.assert_array_equal(case.human_starts, again.human_starts)
        walls = case.obstacle_map
        assert walls.clearance(case.human_starts).min() >= 0.3
        assert walls.clearance(case.robot_start).min() >= 0.3
        assert walls.clearance(case.robot_goal).min() >= 0.3
    assert not np.allclose(draw_case(family, 0, n).human_starts, draw_case(family, 1000, n).human_starts)


def test_random_obstacle_parts_come_from_their_own_stream():
    family = parse_family(MINIMAL)
    pillars = [draw_case(family, 7, k).obstacles[-1] for k in (1, 3)]
    assert pillars[0] == pillars[1] == draw_obstacles(family, 7)[-1]  # not moved by how many humans are drawn
    assert draw_obstacles(family, 7)[-1] != draw_obstacles(family, 8)[-1]


def test_the_doorway_gap_and_corridor_width_are_the_documented_ones():
    door = load_family("doorway").walls
    assert door[1].start[0] - door[0].end[0] - door[0].thickness == pytest.approx(1.1)
    corridor = load_family("corridor").walls
    assert corridor[1].start[1] - corridor[0].start[1] - corridor[0].thickness == pytest.approx(2.7)


@pytest.mark.parametrize("change, message", [
    (("[robot]", "[robot]\nspeed = 2"), "robot: unknown key speed"),
    (('name = "hall"', 'name = "hall"\nwidth = 3'), "top level: unknown key width"),
    (("start = [0.0, -3.0]", "start = [-2.0, 1.0]"), "robot.start: a wall crosses it"),
    (("goal = { x = [-3.0, 3.0], y = [-3.5, -1.5] }", "goal = { x = [-3.0, -2.0], y = [0.95, 1.05] }"),
     "flows[0].goal: a wall covers it"),
    (("[[flows]]", "[[flow]]"), "unknown key flow"),
    (("radius = 0.3", "radius = -1"), "pillars[0]"),
])
def test_bad_files_fail_naming_the_key(change, message):
    with pytest.raises(ScenarioFileError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_family(MINIMAL.replace(*change), "bad.toml")


def test_regions_too_small_for_the_crowd_are_refused_on_load():
    crowded = MINIMAL.replace('name = "hall"', 'name = "hall"\nn_humans = 30').replace("y = [1.5, 3.5]", "y = [1.5, 1.6]")
    with pytest.raises(ScenarioFileError, match="no feasible case for 30 humans"):
        parse_family(crowded, "crowded.toml")


def test_scenario_file_plays_in_the_env(tmp_path):
    path = tmp_path / "hall.toml"
    path.write_text(MINIMAL)
    env = CrowdNavEnv(scenario_file=str(path), n_humans=3)
    observation, _ = env.reset(seed=1000)
    assert observation["obstacles"].shape == (2, 5)
    assert env.unwrapped.scenario.human_starts.shape == (3, 2)
    env.close()
    with pytest.raises(ScenarioFileError, match="no scenario file"):
        CrowdNavEnv(scenario_file=str(tmp_path / "missing.toml"))


def test_groups_stand_what_the_crowd_leaves_after_a_walker_per_flow():
    family = load_family("groups")
    small = draw_case(family, 1000, 4)  # 2 flows: one group of 2
    assert (small.human_goals == small.human_starts).all(axis=1).sum() == 2
    large = draw_case(family, 1000, 10)
    assert 4 <= (large.human_goals == large.human_starts).all(axis=1).sum() <= 8
    with pytest.raises(ValueError, match="needs at least 4 humans"):
        CrowdNavEnv(scenario="groups", n_humans=3)


def test_cli_plays_a_shipped_family_and_a_file(tmp_path, capsys):
    path = tmp_path / "hall.toml"
    path.write_text(MINIMAL)
    for name, flags in (("corridor", ["--scenario", "corridor"]), ("file", ["--scenario-file", str(path)])):
        out = tmp_path / name
        code = main(["eval", "--policy", "straight", "--humans", "5", "--cases", "3", "--out", str(out), "--quiet",
                     "--workers", "1", *flags])
        assert code == 0
        rows = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
        assert len(rows) == 3
    capsys.readouterr()


def test_the_documented_example_file_loads_and_plays():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    family = parse_family(example, "docs/scenarios.md")
    case = draw_case(family, 1000, family.n_humans)
    assert len(case.obstacles) == 3 and case.human_starts.shape == (5, 2)
