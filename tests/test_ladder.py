"""The sim-to-real ladder: rung presets, their runs, and the ladder command."""

from __future__ import annotations

import json

import pytest

from mjcrowd import rungs
from mjcrowd.cli import main
from mjcrowd.config import EnvConfig
from mjcrowd.env import CrowdNavEnv
from mjcrowd.evaluation.ladder import run_ladder
from mjcrowd.evaluation.report import format_ladder_table, load_ladder_runs, write_report
from mjcrowd.evaluation.rollout import run_episode
from mjcrowd.policies import make_policy
from mjcrowd.robots.scout_mini.constants import CIRCUMSCRIBED_RADIUS

SEEDS = [1000, 1001]


def test_presets_are_cumulative_one_difference_each():
    ladder = rungs.LADDER
    assert [r.name for r in ladder] == ["holonomic", "holonomic+footprint", "unicycle", "mujoco", "+delay",
                                        "+randomised", "real"]
    assert ladder[0].factors == () and ladder[0].world == "holonomic"
    added = [before.differences(after) for before, after in zip(ladder, ladder[1:])]
    assert added == [["footprint"], ["world"], ["world"], ["delay"], ["randomised"], ["perception"]]
    # Cumulative: a factor once on stays on.
    for before, after in zip(ladder, ladder[1:]):
        assert set(before.factors) <= set(after.factors)
    assert ladder[-1].factors == tuple(rungs.FACTORS)
    for rung in (*ladder, *rungs.FACTOR_RUNGS.values(), rungs.BARE_MUJOCO):
        EnvConfig(**rung.env_kwargs())  # every preset is a valid env
    # Single factors: each alone on today's MuJoCo world.
    for name, rung in rungs.FACTOR_RUNGS.items():
        assert rungs.BARE_MUJOCO.differences(rung) == [name.split("+")[1]]
    assert rungs.BARE_MUJOCO.factors == ()
    assert rungs.get_rung("+perception") is rungs.RUNGS["real"]


def test_the_training_rung_is_reals_delays_and_perception_on_the_unicycle_world():
    rung = rungs.get_rung("unicycle+delay+perception")
    assert rungs.RUNGS["unicycle"].differences(rung) == ["delay", "perception"]
    assert rungs.RUNGS["real"].differences(rung) == ["world", "randomised"]
    real = rungs.RUNGS["real"]
    assert (rung.perception, rung.actuation_delay, rung.observation_delay) == (
        real.perception, real.actuation_delay, real.observation_delay)
    EnvConfig(**rung.env_kwargs())
    # Not a ladder rung, but a checkpoint trained on it can be asked for by it.
    assert rung not in rungs.LADDER and rung.name in rungs.TRAINED_ON and rung.name in rungs.rung_names()


def test_real_true_pose_is_real_with_an_exact_pose_and_nothing_else():
    import numpy as np

    true_pose = rungs.get_rung("real-true-pose")
    assert rungs.RUNGS["real"].differences(true_pose) == ["perception"]
    assert true_pose.perception.lidar == rungs.RUNGS["real"].perception.lidar
    assert true_pose.perception.tracker == rungs.RUNGS["real"].perception.tracker
    errors = {}
    for name in ("real", "real-true-pose"):
        env = CrowdNavEnv(n_humans=3, **rungs.get_rung(name).env_kwargs())
        env.reset(seed=1000)
        for _ in range(4):
            env.step(np.zeros(2))
        errors[name] = env._sensing.pose_error.value.copy()
        env.close()
    assert np.all(errors["real-true-pose"] == 0.0)
    assert np.all(errors["real"] != 0.0)


def test_a_user_rung_needs_no_package_edit(tmp_path):
    slow = rungs.RUNGS["unicycle"].with_factors(name="unicycle+slow", actuation_delay=0.05, adds="50 ms")
    assert rungs.RUNGS["unicycle"].differences(slow) == ["delay"]
    payload = run_ladder("straight", {}, {"n_humans": 5}, SEEDS[:1], tmp_path / "own",
                            rungs=[rungs.RUNGS["unicycle"], slow], workers=1, progress=False)
    assert [row["name"] for row in payload["rungs"]] == ["unicycle", "unicycle+slow"]
    assert (tmp_path / "own" / "unicycle+slow" / "episodes.jsonl").exists()


def test_bare_mujoco_rung_is_todays_mujoco_world():
    """Every factor off (a 0.3 m policy on the mujoco rung): the same episodes as world='mujoco'."""
    policy = make_policy("orca")
    trained_like = rungs.for_policy(rungs.RUNGS["mujoco"], footprint=False)
    for rung in (rungs.BARE_MUJOCO, trained_like):
        assert rung.factors == () and rung.world == "mujoco"
        records = []
        for kwargs in ({"world": "mujoco"}, rung.env_kwargs()):
            env = CrowdNavEnv(n_humans=5, robot_visible=True, **kwargs)
            records.append([run_episode(env, policy, seed).to_json() for seed in SEEDS])
            env.close()
        assert records[0] == records[1]


def _episodes(out):
    return {p.relative_to(out): p.read_bytes() for p in out.rglob("episodes.jsonl")}


def test_tiny_ladder_writes_ladder_json_and_resumes(tmp_path):
    small = [rungs.RUNGS[name] for name in ("holonomic", "holonomic+footprint", "unicycle", "mujoco")]
    out = tmp_path / "ladders"
    payloads = {}
    for policy in ("orca", "straight"):
        payloads[policy] = run_ladder(policy, {}, {"n_humans": 5}, SEEDS, out / policy, rungs=small,
                                      workers=1, progress=False)
        table = format_ladder_table(payloads[policy])
        assert "holonomic+footprint" in table and "radius (m)" in table
    saved = json.loads((out / "orca" / "ladder.json").read_text())
    assert {"mode", "policy", "policy_kwargs", "env_kwargs", "humans", "robot_visible", "footprint", "cases",
            "seeds", "rungs"} <= set(saved)
    assert saved["mode"] == "ladder" and saved["cases"] == 2 and saved["seeds"] == [1000, 1001]
    row_keys = {"name", "adds", "factors", "world", "footprint", "robot_radius", "dir", "same_as", "summary",
                "change", "perception"}
    for row in saved["rungs"]:
        assert row_keys <= set(row)
        assert {"success_rate", "collision_rate", "timeout_rate", "nav_time"} <= set(row["summary"])
        assert row["perception"] is None
    radii = [row["robot_radius"] for row in saved["rungs"]]
    assert radii == [0.3, CIRCUMSCRIBED_RADIUS, CIRCUMSCRIBED_RADIUS, CIRCUMSCRIBED_RADIUS]  # ORCA: the true body
    assert saved["rungs"][0]["change"] is None
    second = saved["rungs"][1]
    assert second["change"]["compared_to"] == "holonomic"
    assert second["change"]["success_rate"] == pytest.approx(
        second["summary"]["success_rate"] - saved["rungs"][0]["summary"]["success_rate"])
    # The runner writes inside OUT only; one figure over several ladders is the report's.
    assert not (out / "ladder.png").exists() and not (out / "orca" / "ladder.png").exists()
    assert [r["policy"] for r in load_ladder_runs(out)] == ["orca", "straight"]
    assert write_report(out).figures == [out / "ladder.png"] and (out / "ladder.png").stat().st_size > 0
    # Resumes without redoing work: the episodes files are untouched.
    before = _episodes(out / "orca")
    again = run_ladder("orca", {}, {"n_humans": 5}, SEEDS, out / "orca", rungs=small, workers=1, progress=False)
    assert _episodes(out / "orca") == before
    assert json.dumps(again["rungs"]) == json.dumps(payloads["orca"]["rungs"])  # NaN-safe
    # A different run in the same folder is refused, naming the rung folders, and nothing is lost.
    with pytest.raises(ValueError, match="holds another run"):
        run_ladder("straight", {}, {"n_humans": 5}, SEEDS, out / "orca", rungs=small, workers=1, progress=False)
    assert _episodes(out / "orca") == before


def test_trained_policy_keeps_its_radius_unless_forced():
    policy = make_policy("sh-sacgnn", n_humans=5)
    assert (policy.trained_radius, policy.trained_footprint) == (0.3, False)
    from mjcrowd.evaluation.ladder import plan, policy_footprint

    uses, why = policy_footprint("sh-sacgnn", {"n_humans": 5})
    assert uses is False and "0.300 m" in why
    planned = plan(rungs.LADDER, {"n_humans": 5}, uses)
    assert planned[1].same_as == "holonomic"  # the footprint rung is the same env: not played twice
    assert all(not p.rung.footprint for p in planned)
    forced = plan(rungs.LADDER, {"n_humans": 5}, policy_footprint("sh-sacgnn", {"n_humans": 5}, True)[0])
    assert [p.rung.footprint for p in forced] == [False] + [True] * 6 and forced[1].same_as is None


def test_ladder_cli_runs_factors_and_refuses_bad_names(tmp_path, capsys):
    out = tmp_path / "factors"
    argv = ["ladder", "--policy", "straight", "--cases", "1", "--quiet", "--workers", "1", "--out", str(out)]
    assert main([*argv, "--factors", "footprint"]) == 0
    saved = json.loads((out / "ladder.json").read_text())
    assert saved["mode"] == "factors" and [r["name"] for r in saved["rungs"]] == ["bare-mujoco", "mujoco+footprint"]
    assert saved["rungs"][1]["change"]["compared_to"] == "bare-mujoco"
    # The command presents the run inside OUT (table and figure), never beside it.
    assert (out / "ladder.txt").read_text().startswith("sim-to-real ladder: straight to goal")
    assert (out / "ladder.png").stat().st_size > 0 and not (tmp_path / "ladder.png").exists()
    for bad, message in ((["--factors", "delay,wind"], "unknown factor 'wind'"),
                         (["--world", "mujoco"], "--world is not taken"),
                         (["--rung", "real"], "--rung is not taken")):
        assert main([*argv, *bad]) == 2
        assert message in capsys.readouterr().err
    assert main(["eval", "--policy", "orca", "--cases", "1", "--rung", "ceiling"]) == 2
    assert "unknown rung 'ceiling'" in capsys.readouterr().err
    assert main(["gap", "--policy", "orca", "--cases", "1", "--rung", "unicycle"]) == 2
    assert "MuJoCo rung" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown factor"):
        rungs.factor_rung("wind")
    with pytest.raises(ValueError, match="folder name"):
        rungs.Rung("a/b")


def test_rung_flags_resolve_to_env_kwargs():
    from mjcrowd.cli import build_parser
    from mjcrowd.evaluation.request import env_kwargs as _env_kwargs
    from mjcrowd.config import RandomisationConfig
    from mjcrowd.perception.config import PerceptionConfig

    parse = lambda *argv: _env_kwargs(build_parser().parse_args(["eval", "--policy", "orca", *argv]))
    real = parse("--rung", "real")
    assert EnvConfig(**real) == EnvConfig(**{**parse(), **rungs.RUNGS["real"].env_kwargs()})
    # A flag given overrides the rung.
    assert parse("--rung", "real", "--no-perception")["perception"] is None
    assert parse("--rung", "+delay", "--actuation-delay", "0.05")["actuation_delay"] == 0.05
    assert parse("--rung", "mujoco", "--no-footprint")["footprint"] is False
    # Single-factor flags without a rung.
    single = parse("--world", "mujoco", "--randomised", "--perception", "--footprint")
    assert single["randomisation"] == RandomisationConfig() and single["perception"] == PerceptionConfig()
    assert single["footprint"] is True
    # A trained policy takes a rung at its checkpoint's radius, unless --footprint.
    sh = lambda *argv: _env_kwargs(build_parser().parse_args(["eval", "--policy", "sh-sacgnn", *argv]))
    assert sh("--rung", "mujoco")["footprint"] is False and sh("--rung", "mujoco", "--footprint")["footprint"]


def test_a_ladder_run_never_reads_or_writes_beside_its_out(tmp_path, capsys):
    """Issue 23 item 5: a sibling ladder.json of another schema, and a user's
    PARENT/ladder.png, are none of the ladder's business; the figure over
    siblings is `mjcrowd report --dir PARENT`'s."""
    (tmp_path / "older").mkdir()
    (tmp_path / "older" / "ladder.json").write_text(json.dumps({"schema": 0, "rungs": {"holonomic": 0.9}}))
    (tmp_path / "ladder.png").write_bytes(b"the user's own figure")
    out = tmp_path / "straight"
    argv = ["ladder", "--policy", "straight", "--cases", "1", "--quiet", "--workers", "1", "--factors", "footprint"]
    for _ in range(2):  # the first run, and a second beside a sibling that is now a ladder too
        assert main([*argv, "--out", str(out)]) == 0
        assert (tmp_path / "ladder.png").read_bytes() == b"the user's own figure"
        out = tmp_path / "straight-again"
    capsys.readouterr()
    assert main(["report", "--dir", str(tmp_path)]) == 1
    older = tmp_path / "older" / "ladder.json"
    assert f"skipped {older}: not a ladder.json this report reads" in capsys.readouterr().err
    assert (tmp_path / "ladder.png").read_bytes().startswith(b"\x89PNG")  # the report's, over both ladders
