"""The README's headline table comes from `mjcrowd report`: gap runs give the
holonomic and MuJoCo columns, eval runs on the `real` rung the third."""

import json

from mjcrowd.cli import main
from mjcrowd.evaluation.report.headline import rung_name
from mjcrowd.evaluation.request import build_request


def test_the_real_rung_is_recognised_from_a_runs_env_with_or_without_footprint():
    for policy in ("straight", "sacgnn"):  # the true radius, and a checkpoint's 0.3 m
        env = build_request({"policy": policy, "rung": "real", "cases": 1}).spec.to_json()["env_kwargs"]
        assert rung_name(env) == "real"
    plain = build_request({"policy": "straight", "world": "mujoco", "cases": 1}).spec.to_json()["env_kwargs"]
    assert rung_name(plain) == "mujoco"
    tweaked = build_request({"policy": "straight", "rung": "real", "observation_delay": 0.2, "cases": 1})
    assert rung_name(tweaked.spec.to_json()["env_kwargs"]) == "real (custom)"  # another delay is not the rung


def test_report_writes_the_headline_from_gap_and_real_runs(tmp_path, capsys):
    out = tmp_path / "eval"
    common = ["--cases", "2", "--workers", "1", "--quiet"]
    assert main(["gap", "--policy", "straight", *common, "--out", str(out / "straight_h5")]) == 0
    assert main(["eval", "--policy", "straight", "--rung", "real", *common, "--out", str(out / "straight_h5_real")]) == 0
    assert main(["gap", "--policy", "orca", "--humans", "10", *common, "--out", str(out / "orca_h10")]) == 0
    capsys.readouterr()
    assert main(["report", "--dir", str(out)]) == 0
    text = (out / "report.md").read_text()
    table = text.split("## Headline", 1)[1].split("\n\n")[1].splitlines()
    assert table[0] == ("| policy | 5 humans: holonomic | 5 humans: mujoco | 5 humans: real | 10 humans: holonomic | "
                        "10 humans: mujoco |")
    real = json.loads((out / "straight_h5_real" / "summary.json").read_text())
    straight = next(row for row in table if row.startswith("| straight to goal |")).split(" | ")
    assert straight[3].startswith(f"{real['success_rate']:.3f} [")  # the real run's own rate, with its interval
    orca = next(row for row in table if row.startswith("| ORCA |")).split(" | ")
    assert orca[1:4] == ["–", "–", "–"]  # ORCA ran at 10 humans only, and not on real
