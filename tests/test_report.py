import json

import pytest

from mjcrowd.cli import main
from mjcrowd.evaluation.gap import pair_statistics, run_gap
from mjcrowd.evaluation.metrics import EpisodeRecord, summarize
from mjcrowd.evaluation.records import read_episodes
from mjcrowd.evaluation.report import (
    PAPER_TABLES, gap_comparison, load_gap_runs, policy_comparisons, policy_label, write_report)
from mjcrowd.evaluation.statistics import format_p, mcnemar_exact, paired_records, wilson_interval


@pytest.fixture(scope="module")
def gap_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("eval")
    for policy, humans in (("straight", 5), ("orca", 5), ("orca", 10)):
        run_gap(policy, {}, {"n_humans": humans}, [1000, 1001], root / f"{policy}_h{humans}", workers=1,
                progress=False)
    return root


def test_report_gathers_every_gap_run_into_the_paper_tables(gap_dir):
    report = write_report(gap_dir)
    text, figure = report.text, report.figures[0]
    assert figure.exists() and figure.stat().st_size > 0 and report.skipped == [] and report.removed == []
    assert (gap_dir / "report.md").read_text() == text
    tables, gap = text.split("## The sim-to-real gap")
    table_one, table_two = tables.split("### Table II")
    # Paper order: ORCA before the learned or trivial baselines; each run has a row per world.
    assert table_one.index("| ORCA | holonomic") < table_one.index("| straight to goal | holonomic")
    assert "| ORCA | MuJoCo" in table_two and "straight" not in table_two
    assert f"| *SH-SACGNN (paper)* | holonomic | {PAPER_TABLES[10]['sh-sacgnn'][0]:.3f}" in table_two
    # The gap row carries the measured values.
    saved = json.loads((gap_dir / "orca_h10" / "gap.json").read_text())
    m = saved["summaries"]["mujoco"]["success_rate"]
    h = saved["summaries"]["holonomic"]["success_rate"]
    row = next(line for line in gap.splitlines() if line.startswith("| ORCA | 10 |"))
    assert [cell.split(" [")[0] for cell in row.split(" | ")[2:5]] == [f"{h:.3f}", f"{m:.3f}", f"{m - h:+.3f}"]
    # ... each rate with its Wilson interval, the change with its paired interval and McNemar's p.
    n = saved["summaries"]["mujoco"]["episodes"]
    low, high = wilson_interval(round(h * n), n)
    assert row.split(" | ")[2] == f"{h:.3f} [{low:.3f}, {high:.3f}]"
    paired = paired_records(*(read_episodes(gap_dir / "orca_h10" / world / "episodes.jsonl").values()
                              for world in ("holonomic", "mujoco")))
    assert row.split(" | ")[4:6] == [f"{paired.difference:+.3f} [{paired.low:+.3f}, {paired.high:+.3f}]",
                                     format_p(paired.p_mcnemar)]
    # Tables I and II: success, collision and timeout cells carry their intervals too.
    orca = next(line for line in table_one.splitlines() if line.startswith("| ORCA | holonomic"))
    s = json.loads((gap_dir / "orca_h5" / "gap.json").read_text())["summaries"]["holonomic"]
    for cell, outcome in zip(orca.split(" | ")[2:5], ("success", "collision", "timeout")):
        low, high = wilson_interval(round(s[f"{outcome}_rate"] * 2), 2)
        assert cell == f"{s[f'{outcome}_rate']:.3f} [{low:.3f}, {high:.3f}]"


def test_report_labels_and_errors(gap_dir, tmp_path, capsys):
    assert [r["label"] for r in load_gap_runs(gap_dir)] == ["ORCA", "straight to goal", "ORCA"]
    assert policy_label("sh-sacgnn", {"trained_world": "mujoco"}) == "SH-SACGNN (fine-tuned in MuJoCo)"
    assert policy_label("sh-sacgnn", {"trained_world": "mujoco", "rule": "mean"}) == \
        "SH-SACGNN (fine-tuned in MuJoCo) [mean action]"
    assert policy_label("sh-sacgnn", {"deterministic": True}) == "SH-SACGNN [mean action]"
    assert main(["report", "--dir", str(tmp_path)]) == 2
    assert "no gap.json" in capsys.readouterr().err


def _record(seed: int, outcome: str) -> EpisodeRecord:
    return EpisodeRecord(case=seed, seed=seed, outcome=outcome, nav_time=10.0, steps=40, discomfort_steps=0,
                         discomfort_gap_sum=0.0, min_gap=0.5, path_length=8.0, human_collisions=0, return_=1.0,
                         human_starts=[])


def _fake_gap_run(root, name: str, policy: str, outcomes: dict[str, list[str]]) -> None:
    """A gap run's files, written by hand: gap.json and each world's episodes.jsonl."""
    records = {world: [_record(seed, o) for seed, o in enumerate(seq)] for world, seq in outcomes.items()}
    for world, recs in records.items():
        (root / name / world).mkdir(parents=True)
        (root / name / world / "episodes.jsonl").write_text(
            "".join(json.dumps(r.to_json()) + "\n" for r in recs))
    payload = {"policy": policy, "policy_kwargs": {}, "env_kwargs": {"n_humans": 5},
               "summaries": {w: summarize(r) for w, r in records.items()},
               "pairs": pair_statistics(records["holonomic"], records["mujoco"])}
    (root / name / "gap.json").write_text(json.dumps(payload))


def test_gap_and_policies_are_paired_comparisons_on_the_same_cases(tmp_path):
    s, c, t = "success", "collision", "timeout"
    # SACGNN and SH-SACGNN on the same 12 cases. Holonomic: SH-SACGNN wins 5 cases SACGNN loses
    # and loses 1 it wins. MuJoCo: SACGNN loses 6 of its holonomic successes and gains none.
    sacgnn = {"holonomic": [s] * 6 + [c] * 5 + [s], "mujoco": [c] * 6 + [c] * 5 + [s]}
    sh = {"holonomic": [s] * 11 + [t], "mujoco": [s] * 6 + [t] * 6}
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", sacgnn)
    _fake_gap_run(tmp_path, "sh-sacgnn_h5", "sh-sacgnn", sh)
    runs = load_gap_runs(tmp_path)
    gap = gap_comparison(runs[0])  # SACGNN: holonomic 7/12, MuJoCo 1/12, lost 6, gained 0
    assert (gap.n, gap.lost, gap.gained) == (12, 6, 0)
    assert gap.difference == -0.5 and gap.p_mcnemar == mcnemar_exact(6, 0) == 2 * 0.5 ** 6
    d = [-1.0] * 6 + [0.0] * 6  # the per-case differences: sd (ddof 1) / sqrt(n)
    mean = sum(d) / 12
    se = (sum((x - mean) ** 2 for x in d) / 11 / 12) ** 0.5
    assert abs(gap.se - se) < 1e-12 and abs(gap.low - (mean - 1.959963984540054 * se)) < 1e-9
    table = policy_comparisons(runs)
    holonomic = next(line for line in table.splitlines() if line.startswith("| 5 | holonomic |"))
    cells = holonomic.removesuffix(" |").split(" | ")
    assert cells[2:4] == ["SACGNN", "SH-SACGNN"]
    assert cells[7] == "5 / 1" and cells[8] == f"{mcnemar_exact(1, 5):.3f}"  # only B / only A succeeds
    assert cells[6].startswith(f"{(11 - 7) / 12:+.3f} [")
    mujoco = next(line for line in table.splitlines() if line.startswith("| 5 | MuJoCo |"))
    assert mujoco.split(" | ")[7] == "6 / 1"  # SH-SACGNN alone on cases 0-5, SACGNN alone on case 11
    text = write_report(tmp_path).text
    assert "## The learned policies compared, case by case" in text and table in text
    # Runs on different cases are not paired.
    (tmp_path / "sh-sacgnn_h5" / "mujoco" / "episodes.jsonl").write_text(
        json.dumps(_record(99, s).to_json()) + "\n")
    assert "| 5 | MuJoCo |" not in policy_comparisons(load_gap_runs(tmp_path))


def test_runs_in_other_families_get_their_own_rows_and_are_never_paired(tmp_path):
    s, c = "success", "collision"
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", {"holonomic": [s, s, c], "mujoco": [s, c, c]})
    _fake_gap_run(tmp_path, "sh-sacgnn_h5", "sh-sacgnn", {"holonomic": [s, s, s], "mujoco": [s, s, c]})
    _fake_gap_run(tmp_path, "sh-sacgnn_corridor_h5", "sh-sacgnn", {"holonomic": [c, c, c], "mujoco": [c, c, c]})
    spec = json.loads((tmp_path / "sh-sacgnn_corridor_h5" / "gap.json").read_text())
    spec["env_kwargs"]["scenario"] = "corridor"
    (tmp_path / "sh-sacgnn_corridor_h5" / "gap.json").write_text(json.dumps(spec))
    runs = load_gap_runs(tmp_path)
    assert sorted(r["label"] for r in runs) == ["SACGNN", "SH-SACGNN", "SH-SACGNN · corridor"]
    table = policy_comparisons(runs)
    # The same seeds draw other cases in the corridor: only SACGNN against SH-SACGNN on the open floor.
    assert "corridor" not in table and table.count("| 5 | holonomic |") == 1
    headline = write_report(tmp_path).text.split("## Headline", 1)[1].split("\n## ", 1)[0]
    assert "| SH-SACGNN · corridor | 0.000 [" in headline and "| SH-SACGNN | 1.000 [" in headline
    # Humans who react are named too: they are not the protocol's.
    spec["env_kwargs"].update(crowd="social-force", robot_visible=True)
    (tmp_path / "sh-sacgnn_corridor_h5" / "gap.json").write_text(json.dumps(spec))
    assert "SH-SACGNN · corridor · social-force humans · humans see the robot" in [
        r["label"] for r in load_gap_runs(tmp_path)]


def _fake_ladder_run(root, name: str, policy: str = "straight") -> None:
    """A ladder run's ladder.json, written by hand: one rung."""
    summary = summarize([_record(0, "success"), _record(1, "collision")])
    rung = {"name": "holonomic", "adds": "", "factors": [], "world": "holonomic", "footprint": False,
            "robot_radius": 0.3, "dir": "holonomic", "same_as": None, "summary": summary, "change": None,
            "perception": None}
    payload = {"mode": "ladder", "policy": policy, "policy_kwargs": {}, "env_kwargs": {}, "humans": 5,
               "robot_visible": False, "footprint": {"uses_true_radius": True, "why": "the true radius"},
               "cases": 2, "seeds": [0, 1], "rungs": [rung]}
    (root / name).mkdir(parents=True)
    (root / name / "ladder.json").write_text(json.dumps(payload))


S, C, T = "success", "collision", "timeout"
_TWELVE = {"holonomic": [S] * 6 + [C] * 6, "mujoco": [S] * 3 + [C] * 9}


def _truncated(root, name: str, file: str) -> str:
    text = (root / name / file).read_text()
    return text[: len(text) // 2]


# Issue 23 item 3: each kind of unreadable input, beside intact ones.
@pytest.mark.parametrize("file, content, why", [
    ("gap.json", "truncated", "not JSON, truncated or corrupt"),
    ("gap.json", "{}", "policy is missing"),
    ("gap.json", "[1, 2]", "the top level is a list, not an object"),
    ("ladder.json", "truncated", "not JSON, truncated or corrupt"),
    ("ladder.json", "{}", "policy is missing"),
    ("ladder.json", "[1, 2]", "the top level is a list, not an object"),
], ids=["gap-truncated", "gap-{}", "gap-[1,2]", "ladder-truncated", "ladder-{}", "ladder-[1,2]"])
def test_report_names_each_file_it_skips_and_fails_unless_skip_bad(tmp_path, capsys, file, content, why):
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", _TWELVE)
    _fake_ladder_run(tmp_path, "ladder_straight")
    _fake_gap_run(tmp_path, "bad", "orca", _TWELVE) if file == "gap.json" else _fake_ladder_run(tmp_path, "bad")
    bad = tmp_path / "bad" / file
    bad.write_text(_truncated(tmp_path, "bad", file) if content == "truncated" else content)
    assert main(["report", "--dir", str(tmp_path)]) == 1
    out, err = capsys.readouterr()
    assert f"mjcrowd: skipped {bad}: " in err and why in err and "no gap.json" not in err
    # The intact runs are all there, and report.md says what it left out.
    assert "| SACGNN | 5 |" in out and "| straight to goal | 5 | 0.300 | 0.500 |" in out
    report = (tmp_path / "report.md").read_text()
    assert "## Skipped inputs" in report and f"`{bad}`" in report and "| ORCA |" not in report
    assert main(["report", "--dir", str(tmp_path), "--skip-bad"]) == 0
    assert why in capsys.readouterr().err  # still said, but not an error


def test_one_intact_gap_json_beside_a_corrupt_one_is_reported(tmp_path, capsys):
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", _TWELVE)
    _fake_gap_run(tmp_path, "orca_h5", "orca", _TWELVE)
    (tmp_path / "orca_h5" / "gap.json").write_text(_truncated(tmp_path, "orca_h5", "gap.json"))
    assert main(["report", "--dir", str(tmp_path)]) == 1
    out, err = capsys.readouterr()
    assert "no gap.json or ladder.json" not in err and "orca_h5/gap.json: not JSON" in err
    assert "## The sim-to-real gap" in out and "| SACGNN | 5 |" in out and (tmp_path / "gap.png").exists()


def test_a_torn_episodes_line_is_named_not_dropped(tmp_path, capsys):
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", _TWELVE)
    _fake_gap_run(tmp_path, "sh-sacgnn_h5", "sh-sacgnn", _TWELVE)
    _fake_gap_run(tmp_path, "orca_h5", "orca", _TWELVE)  # compared with nothing: read all the same
    episodes, orca = (tmp_path / name / "episodes.jsonl" for name in ("sh-sacgnn_h5/mujoco", "orca_h5/holonomic"))
    for path, torn in ((episodes, 4), (orca, 0)):
        lines = path.read_text().splitlines()
        lines[torn] = lines[torn][:30]  # torn, and not at the end of the file
        path.write_text("\n".join(lines) + "\n")
    assert main(["report", "--dir", str(tmp_path)]) == 1
    out, err = capsys.readouterr()
    assert f"mjcrowd: skipped {episodes}: line 5 not an episode record" in err
    assert f"mjcrowd: skipped {orca}: line 1 not an episode record" in err
    # The holonomic pairing stands; the MuJoCo one, missing a case, is left out and said to be.
    assert "| 5 | holonomic | SACGNN | SH-SACGNN |" in out and "| 5 | MuJoCo | SACGNN |" not in out
    assert f"`{episodes}`" in (tmp_path / "report.md").read_text()
    with pytest.raises(ValueError, match="line 5 not an episode record"):  # no list to collect it in: an error
        policy_comparisons(load_gap_runs(tmp_path))


def test_a_stale_gap_png_is_redrawn_or_removed(tmp_path, capsys):
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", _TWELVE)
    _fake_gap_run(tmp_path, "orca_h5", "orca", _TWELVE)
    _fake_ladder_run(tmp_path, "ladder_straight")
    gap_png = tmp_path / "gap.png"
    assert write_report(tmp_path).figures == [gap_png, tmp_path / "ladder.png"]
    two_runs = gap_png.read_bytes()
    # A run gone: the figure is drawn again from the run left.
    for path in sorted((tmp_path / "orca_h5").rglob("*"), reverse=True):
        path.rmdir() if path.is_dir() else path.unlink()
    (tmp_path / "orca_h5").rmdir()
    assert write_report(tmp_path).figures[0] == gap_png and gap_png.read_bytes() != two_runs
    # The last gap run unreadable: gap.png is removed, and the command says so.
    (tmp_path / "sacgnn_h5" / "gap.json").write_text("{")
    assert main(["report", "--dir", str(tmp_path), "--skip-bad"]) == 0
    out = capsys.readouterr().out
    assert not gap_png.exists() and f"removed {gap_png} (no readable run left to draw)" in out
    assert "## The sim-to-real gap" not in (tmp_path / "report.md").read_text()
    # Nothing readable: an error, and no report.md or figure is left describing the runs.
    (tmp_path / "ladder_straight" / "ladder.json").write_text("[1, 2]")
    assert main(["report", "--dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "none of the 2 gap.json and ladder.json files" in err and "removed the stale report.md, ladder.png" in err
    assert not (tmp_path / "report.md").exists() and not (tmp_path / "ladder.png").exists()


def test_every_policy_is_compared_with_the_baseline(tmp_path, capsys):
    # ORCA, straight and SACGNN on the same 12 cases. Only SACGNN is in the family:
    # without a baseline there is no pair, as before.
    _fake_gap_run(tmp_path, "orca_h5", "orca", {"holonomic": [S] * 4 + [C] * 8, "mujoco": [C] * 12})
    _fake_gap_run(tmp_path, "straight_h5", "straight", {"holonomic": [C] * 12, "mujoco": [C] * 12})
    _fake_gap_run(tmp_path, "sacgnn_h5", "sacgnn", {"holonomic": [S] * 10 + [T] * 2, "mujoco": [S] * 12})
    runs = load_gap_runs(tmp_path)
    assert policy_comparisons(runs) == ""
    for name in ("orca", "ORCA", "Orca"):  # a policy name or a row label, either case
        table = policy_comparisons(runs, baseline=name)
        rows = [line.removesuffix(" |").split(" | ")[1:4] for line in table.splitlines()[2:]]
        assert rows == [["holonomic", "ORCA", "straight to goal"], ["holonomic", "ORCA", "SACGNN"],
                        ["MuJoCo", "ORCA", "straight to goal"], ["MuJoCo", "ORCA", "SACGNN"]]
    sacgnn = next(line for line in table.splitlines() if line.startswith("| 5 | holonomic | ORCA | SACGNN |"))
    cells = sacgnn.removesuffix(" |").split(" | ")
    assert cells[7] == "6 / 0" and cells[8] == f"{mcnemar_exact(0, 6):.3f}"  # cases 4-9: only SACGNN succeeds
    assert cells[6].startswith(f"{(10 - 4) / 12:+.3f} [")
    assert main(["report", "--dir", str(tmp_path), "--baseline", "ORCA"]) == 0
    out = capsys.readouterr().out
    assert "## Every policy against the baseline (ORCA), case by case" in out and sacgnn in out
    assert main(["report", "--dir", str(tmp_path), "--baseline", "rgl"]) == 2
    assert "no gap run is --baseline 'rgl'" in capsys.readouterr().err


def test_two_runs_of_the_baseline_policy_are_compared_once(tmp_path):
    _fake_gap_run(tmp_path, "orca_h5", "orca", _TWELVE)
    _fake_gap_run(tmp_path, "straight_h5", "straight", _TWELVE)
    payload = json.loads((tmp_path / "straight_h5" / "gap.json").read_text())
    payload["policy"], payload["policy_kwargs"] = "orca", {"rule": "mean"}  # a second ORCA row
    (tmp_path / "straight_h5" / "gap.json").write_text(json.dumps(payload))
    table = policy_comparisons(load_gap_runs(tmp_path), baseline="orca")
    assert [line.split(" | ")[2:4] for line in table.splitlines()[2:]] == [["ORCA", "ORCA [mean action]"]] * 2


def test_social_metrics_table_with_bootstrap_intervals(gap_dir):
    from mjcrowd.evaluation.report.social import HEADERS, mean_cell
    from mjcrowd.evaluation.statistics import bootstrap_mean_interval

    text = write_report(gap_dir).text
    assert "## Social metrics" in text
    section = text.split("## Social metrics", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.lower().startswith("| straight")]
    records = list(read_episodes(gap_dir / "straight_h5" / "holonomic" / "episodes.jsonl").values())
    compliance = [r.social["personal_space_compliance"] for r in records]
    holonomic = next(row for row in rows if "| holonomic |" in row).removesuffix(" |").split(" | ")
    assert len(holonomic) == len(HEADERS)
    assert holonomic[2] == str(len(records)) and holonomic[3] == mean_cell(compliance, "{:.3f}")
    assert holonomic[3].startswith(f"{sum(compliance) / len(compliance):.3f} [")
    low, high = bootstrap_mean_interval(compliance)
    assert min(compliance) <= low <= high <= max(compliance)
    mujoco = next(row for row in rows if "| MuJoCo |" in row).removesuffix(" |").split(" | ")
    hits = [r.who_hit_whom for r in read_episodes(gap_dir / "straight_h5" / "mujoco" / "episodes.jsonl").values()]
    assert mujoco[-1] == (f"{sum(h['robot_into_person'] for h in hits)} / "
                          f"{sum(h['person_into_robot'] for h in hits)}")  # who hit whom, counted in MuJoCo
    assert holonomic[-1] == "-"  # no contacts in the kinematic world


def test_no_social_table_for_runs_written_before_the_metrics(tmp_path):
    _fake_gap_run(tmp_path, "orca_h5", "orca", _TWELVE)  # records without social metrics
    assert "## Social metrics" not in write_report(tmp_path).text


def test_a_ladder_label_says_how_the_humans_react():
    from mjcrowd.evaluation.report import ladder_label

    run = {"policy": "orca", "policy_kwargs": {}, "env_kwargs": {}}
    assert ladder_label(run) == policy_label("orca", {})
    assert ladder_label({**run, "robot_visible": True}) == f"{policy_label('orca', {})} (robot visible)"
    assert ladder_label({**run, "env_kwargs": {"crowd": "social-force"}}) == \
        f"{policy_label('orca', {})} (social-force humans)"


def _walled_gap_run(root, name: str, old: bool = False) -> None:
    """A doorway gap run by hand: one MuJoCo collision into a wall, one into a
    person (the robot ran into them); with ``old``, summaries as written before
    ``obstacle_collision_rate`` and ``who_hit_whom`` existed."""
    from dataclasses import replace

    records = {"holonomic": [replace(_record(0, S), social=None), _record(1, C), _record(2, C)],
               "mujoco": [_record(0, S), _record(1, C), _record(2, C)]}
    records["holonomic"][1] = replace(records["holonomic"][1], collision_with="obstacle")
    records["holonomic"][2] = replace(records["holonomic"][2], collision_with="human")
    records["mujoco"] = [replace(r, collision_with=w, who_hit_whom=h) for r, w, h in zip(
        records["mujoco"], (None, "obstacle", "human"),
        ({"robot_into_person": 0, "person_into_robot": 0}, {"robot_into_person": 0, "person_into_robot": 0},
         {"robot_into_person": 1, "person_into_robot": 2}))]
    summaries = {w: summarize(r) for w, r in records.items()}
    if old:
        for summary in summaries.values():
            summary.pop("obstacle_collision_rate")
            summary.pop("who_hit_whom", None)
    for world, recs in records.items():
        (root / name / world).mkdir(parents=True)
        (root / name / world / "episodes.jsonl").write_text("".join(json.dumps(r.to_json()) + "\n" for r in recs))
    payload = {"policy": "straight", "policy_kwargs": {}, "env_kwargs": {"n_humans": 5, "scenario": "doorway"},
               "summaries": summaries, "pairs": pair_statistics(records["holonomic"], records["mujoco"])}
    (root / name / "gap.json").write_text(json.dumps(payload))


def _table_rows(text: str, section: str, start: str) -> list[list[str]]:
    body = text.split(section, 1)[1].split("\n## ", 1)[0]
    return [_cells(line) for line in body.splitlines() if line.startswith(start)]


def _cells(line: str) -> list[str]:
    return line.removeprefix("| ").removesuffix(" |").split(" | ")


def test_the_report_says_what_hit_what_where_the_runs_have_it(tmp_path):
    from mjcrowd.evaluation.report.gap import GAP_HEADERS
    from mjcrowd.evaluation.report.paper import HEADERS as PAPER_HEADERS

    _walled_gap_run(tmp_path / "new", "straight_doorway")
    text = write_report(tmp_path / "new").text
    # Tables I/II: one of the three episodes hit a wall, in each world; MuJoCo's who hit whom.
    header, = _table_rows(text, "### Table I", "| method")
    assert header[len(PAPER_HEADERS):] == ["collision: of which obstacles", "robot→person / person→robot"]
    # The row names its family, so a policy in two families never shares a row.
    holonomic, = _table_rows(text, "### Table I", "| straight to goal · doorway | holonomic")
    mujoco, = _table_rows(text, "### Table I", "| straight to goal · doorway | MuJoCo")
    assert holonomic[-2:] == [f"{1 / 3:.3f}", "-"] and mujoco[-2:] == [f"{1 / 3:.3f}", "1 / 2"]
    # The gap table and the per-scenario table carry them too.
    gap_header, = _table_rows(text, "## The sim-to-real gap", "| policy")
    gap_row, = _table_rows(text, "## The sim-to-real gap", "| straight to goal · doorway")
    assert gap_header[len(GAP_HEADERS):] == ["MuJoCo collisions: of which obstacles",
                                             "MuJoCo who hit whom: robot→person / person→robot"]
    assert gap_row[-2:] == [f"{1 / 3:.3f}", "1 / 2"]
    scenario, = _table_rows(text, "## Per scenario family", "| doorway")
    assert scenario[1] == "straight to goal"  # the family has its own column there
    assert scenario[3:] == ["0.333 [0.061, 0.792]", f"{2 / 3:.3f}", f"{1 / 3:.3f}",
                            "0.333 [0.061, 0.792]", f"{2 / 3:.3f}", f"{1 / 3:.3f}", "1 / 2"]
    # Runs written before the keys: the tables they always had, column for column.
    _walled_gap_run(tmp_path / "old", "straight_doorway", old=True)
    old = write_report(tmp_path / "old").text
    assert "obstacles" not in old and "person" not in old.split("## Social metrics")[0]
    assert _table_rows(old, "### Table I", "| method")[0] == PAPER_HEADERS
    assert _table_rows(old, "## The sim-to-real gap", "| policy")[0] == GAP_HEADERS


def test_crowdnav_runs_get_no_obstacle_column_and_ladders_say_who_hit_whom(gap_dir, tmp_path):
    from mjcrowd.evaluation.report.ladder import LADDER_HEADERS, ladder_markdown

    text = write_report(gap_dir).text  # circle crossing: no walls, no obstacle collisions
    assert "of which obstacles" not in text and "## Per scenario family" not in text
    assert "MuJoCo who hit whom: robot→person / person→robot" in text  # new gap runs carry it
    summary = summarize([_record(0, "success"), _record(1, "collision")])
    rung = {"name": "bare-mujoco", "world": "mujoco", "robot_radius": 0.3, "same_as": None, "change": None,
            "perception": None, "summary": {**summary, "who_hit_whom": {"robot_into_person": 3,
                                                                       "person_into_robot": 4}}}
    run = {"mode": "ladder", "policy": "straight", "policy_kwargs": {}, "env_kwargs": {"scenario": "corridor"},
           "humans": 5, "cases": 2, "seeds": [0, 1], "footprint": {"why": "the true radius"}, "rungs": [rung]}
    header, row = (_cells(line) for line in ladder_markdown(run).splitlines()[2:5:2])
    assert header[len(LADDER_HEADERS):] == ["collision: of which obstacles", "robot→person / person→robot"]
    assert row[-2:] == ["0.000", "3 / 4"]
    rung["summary"] = {k: v for k, v in summary.items() if k != "obstacle_collision_rate"}  # an older ladder.json
    assert ladder_markdown(run).splitlines()[2] == "| " + " | ".join(LADDER_HEADERS) + " |"
