"""Sweeps on Ray: the same episodes as `mjcrowd eval`, resumable, on one node or several.

One local Ray instance (2 CPUs) serves the module; the two-node cluster test,
last, starts its own.
"""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest
import ray

from mjcrowd.cli import main
from mjcrowd.evaluation import sweep as sweep_module
from mjcrowd.evaluation.run_dir import RunDirError, read_episodes
from mjcrowd.evaluation.statistics import wilson_interval
from mjcrowd.evaluation.sweep import SweepError, expand, load_sweep, make_sweep, ray_session, run_sweep

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "sweeps" / "smoke.toml"
RUN_FILES = ("spec.json", "episodes.jsonl", "summary.json")


@pytest.fixture(scope="module")
def local_ray():
    with ray_session(cpus=2) as session:
        yield session


def _tiny(cases=8, chunk=2, **shared) -> dict:
    """Two cheap holonomic cells (ORCA and straight to the goal)."""
    return {"chunk": chunk, "eval": {"humans": 5, "cases": cases, "split": "test", **shared},
            "cells": {"orca": {"policy": "orca"}, "straight": {"policy": "straight"}}}


def test_smoke_sweep_writes_what_serial_eval_writes(local_ray, tmp_path):
    sweep = load_sweep(SMOKE)
    assert [cell.name for cell in sweep.cells] == ["orca", "sacgnn"] and sweep.episodes == 20
    result = run_sweep(sweep, tmp_path / "sweep", progress=False)
    assert len(result.ran) == 4 and result.skipped == []  # 2 cells x 10 cases, chunks of 5
    for cell in sweep.cells:
        serial = tmp_path / "serial" / cell.name
        # The cell's own arguments, as `mjcrowd eval` on one worker.
        assert main(["eval", *cell.argv, "--workers", "1", "--quiet", "--out", str(serial)]) == 0
        for name in RUN_FILES:  # byte for byte: the same episodes, case by case, and the same summary
            assert (tmp_path / "sweep" / cell.name / name).read_bytes() == (serial / name).read_bytes(), name
    rows = (tmp_path / "sweep" / "sweep.csv").read_text().splitlines()
    header, orca = rows[0].split(","), dict(zip(rows[0].split(","), rows[1].split(",")))
    assert len(rows) == 3 and header[0] == "cell" and orca["cell"] == "orca" and orca["chunks"] == "2"
    summary = json.loads((tmp_path / "sweep" / "orca" / "summary.json").read_text())
    successes = round(summary["success_rate"] * 10)
    assert float(orca["success_low"]) == pytest.approx(wilson_interval(successes, 10)[0])
    # Every chunk records where it ran.
    chunk = json.loads((tmp_path / "sweep" / "chunks" / "orca" / "1000-1004.json").read_text())
    assert chunk["node_id"] == result.nodes["orca/1000-1004"] and len(chunk["episodes"]) == 5


def test_interrupted_sweep_resumes_without_playing_a_chunk_twice(local_ray, tmp_path, monkeypatch):
    sweep = make_sweep(_tiny(cases=8, chunk=2))  # 8 chunks
    out = tmp_path / "sweep"
    stored = []
    real_store = sweep_module._store_chunk

    def store_then_die(*args):
        done = real_store(*args)
        stored.append(done["cell"] + "/" + done["chunk"])
        if len(stored) == 3:
            raise KeyboardInterrupt  # the sweep is killed after its third chunk is on disk
        return done

    monkeypatch.setattr(sweep_module, "_store_chunk", store_then_die)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, out, progress=False)
    first = {key: (out / "chunks" / f"{key}.json").read_bytes() for key in stored}
    assert len(first) == 3 and len(list((out / "chunks").rglob("*.json"))) == 3
    monkeypatch.setattr(sweep_module, "_store_chunk", real_store)

    again = run_sweep(sweep, out, progress=False)
    assert sorted(again.skipped) == sorted(stored)  # the finished chunks are not played again
    assert not set(again.ran) & set(stored) and len(again.ran) == 5  # every other chunk once
    assert {key: (out / "chunks" / f"{key}.json").read_bytes() for key in stored} == first
    runs = {json.loads(p.read_text())["run"] for p in (out / "chunks").rglob("*.json")}
    assert len(runs) == 2  # each chunk file from one of the two calls
    for cell in sweep.cells:
        lines = (out / cell.name / "episodes.jsonl").read_text().splitlines()
        assert [json.loads(line)["seed"] for line in lines] == list(cell.seeds)  # none missing, none twice
        assert read_episodes(out / cell.name / "episodes.jsonl").keys() == set(cell.seeds)
    # A third run plays nothing and changes nothing.
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != "sweep.csv"}
    third = run_sweep(sweep, out, progress=False)
    assert third.ran == [] and len(third.skipped) == 8
    assert {p: p.read_bytes() for p in before} == before


def test_another_sweep_in_the_same_out_is_refused_unless_overwrite(local_ray, tmp_path, capsys):
    spec = tmp_path / "a.toml"
    spec.write_text('chunk = 2\n[eval]\ncases = 2\n[cells.orca]\npolicy = "orca"\n')
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "orca" in capsys.readouterr().out
    spec.write_text('chunk = 2\n[eval]\ncases = 3\n[cells.orca]\npolicy = "orca"\n[cells.straight]\n'
                    'policy = "straight"\n')
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "holds another sweep" in err and "cells asked, not here: straight" in err and "seeds" in err
    assert main(["sweep", str(spec), "--out", str(out), "--quiet", "--overwrite"]) == 0
    assert sorted(p.name for p in (out / "chunks" / "orca").iterdir()) == ["1000-1001.json", "1002-1002.json"]
    # A cell's directory that holds another eval run is refused too, naming what differs.
    assert main(["eval", "--policy", "straight", "--cases", "1", "--quiet", "--out", str(tmp_path / "x" / "orca"),
                 "--workers", "1"]) == 0
    with pytest.raises(RunDirError, match="policy"):
        run_sweep(load_sweep(spec), tmp_path / "x", progress=False)


def test_spec_errors_name_the_cell():
    grid = {"eval": {"cases": 1}, "grid": {"world": ["holonomic", "mujoco"], "humans": [5, 10]},
            "cells": {"orca": {"policy": "orca"}}}
    assert [name for name, _ in expand(grid)] == ["orca_holonomic_humans5", "orca_holonomic_humans10",
                                                  "orca_mujoco_humans5", "orca_mujoco_humans10"]
    assert expand(grid)[1][1] == {"cases": 1, "policy": "orca", "world": "holonomic", "humans": 10}
    flags = {"eval": {"cases": 1}, "cells": {"a": {"policy": "sacgnn", "deterministic": True, "robot-visible": False}}}
    assert make_sweep(flags).cells[0].argv == ("--cases", "1", "--policy", "sacgnn", "--deterministic",
                                               "--no-robot-visible")
    cases = [
        ({"cells": {"a": {"policy": "orca"}}, "chunks": 3}, "unknown key"),
        ({"cells": {"a": {"policy": "orca", "workers": 2}}}, "set by the sweep"),
        ({"cells": {"a": {"policy": "orca", "humans": [5, 10]}}}, "lists go in"),
        ({"cells": {"a": {"policy": "orca", "world": "x"}}, "grid": {"world": ["mujoco"]}}, "the grid varies"),
        ({"cells": {"a b": {"policy": "orca"}}}, "cannot name"),
        ({"cells": {"a": {"policy": "orca"}}, "chunk": 0}, "chunk must be"),
        ({"eval": {"policy": "orca"}}, "nothing to run"),
        ({"cells": {"bad": {"policy": "orca", "world": "gazebo"}}}, "cell bad .*world"),
        ({"cells": {"bad": {"policy": "orca", "checkpoint": "x.pt"}}}, "cell bad .*checkpoint"),
        ({"cells": {"bad": {"policy": "orca", "no-such-flag": 1}}}, "cell bad .*unknown option .no-such-flag."),
    ]
    for spec, message in cases:
        with pytest.raises(SweepError, match=message):
            make_sweep(spec)


def test_shipped_specs_parse():
    from training.sac.config import TrainConfig
    from training.sweep import load_train_sweep

    evaluation = load_sweep(REPO / "sweeps" / "eval.toml")  # make eval's runs: ORCA + every shipped checkpoint
    names = [cell.name for cell in evaluation.cells]
    assert len(names) == 18 and names[:2] == ["orca_h5_holonomic", "orca_h5_mujoco"]
    assert {cell.spec.env_kwargs["world"] for cell in evaluation.cells} == {"holonomic", "mujoco"}
    assert all(len(cell.seeds) == 500 and cell.seeds[0] == 1000 for cell in evaluation.cells)
    training = load_train_sweep(REPO / "sweeps" / "train_sacgnn_h5.toml")
    assert [run.name for run in training.runs] == ["sacgnn_h5_seed0", "sacgnn_h5_seed1", "sacgnn_h5_seed2"]
    shipped = json.loads((REPO / "docs" / "runs" / "sacgnn_h5" / "config.json").read_text())
    same = TrainConfig(**{k: v for k, v in shipped.items() if k not in ("out", "resume")})  # later fields: defaults
    assert training.runs[0].config == dataclasses.replace(same, out=training.runs[0].config.out)


def test_eval_never_imports_ray(tmp_path):
    code = ("import sys; from mjcrowd.cli import main; "
            "assert main(['eval', '--policy', 'straight', '--cases', '1', '--quiet', '--workers', '1']) == 0; "
            "assert 'ray' not in sys.modules, 'mjcrowd eval imported ray'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, capture_output=True, timeout=120)


def test_eval_workers_fork_safely_after_torch_ran_in_parallel(tmp_path):
    """The shared loop's worker set-up keeps torch to one thread before it loads
    a policy: a forked worker that started an OpenMP team after its parent had
    one would hang (GNU OpenMP cannot be forked)."""
    code = ("import torch; torch.set_num_threads(2); torch.zeros(10 ** 7).add_(1.0); "
            "from mjcrowd.evaluation.evaluate import EvalSpec, evaluate; "
            "spec = EvalSpec('sacgnn', {'n_humans': 5}, {'n_humans': 5}); "
            "records, _ = evaluate(spec, [1000, 1001, 1002, 1003], workers=2, progress=False); "
            "assert len(records) == 4")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, capture_output=True, timeout=120)


def test_training_sweep_runs_seeds_in_parallel_and_summarises(local_ray, tmp_path):
    from training.sweep import make_train_sweep, run_train_sweep

    tiny = dict(il_episodes=4, il_epochs=1, rl_episodes=4, n_envs=2, val_interval=2, val_cases=2, log_interval=2,
                batch_size=16, replay_size=2000, updates_per_step=0.25, threads=1, n_humans=2, variant="sacgnn")
    sweep = make_train_sweep({"train": tiny, "grid": {"seed": [0, 1]}}, tmp_path / "runs")
    assert [run.name for run in sweep.runs] == ["sacgnn_h2_seed0", "sacgnn_h2_seed1"]
    result = run_train_sweep(sweep, progress=False)
    assert sorted(result["ran"]) == ["sacgnn_h2_seed0", "sacgnn_h2_seed1"]
    assert "| sacgnn | 2 | holonomic | 4 | 0, 1 |" in result["summary"]
    rows = (tmp_path / "runs" / "summary.csv").read_text().splitlines()
    assert len(rows) == 3 and (tmp_path / "runs" / "validation.png").stat().st_size > 0
    for run in sweep.runs:
        assert (Path(run.config.out) / "best.pt").exists() and (Path(run.config.out) / "sweep.log").exists()
    # Rerun: both finished, nothing trained again; a run directory of another config is refused.
    again = run_train_sweep(sweep, progress=False)
    assert again["ran"] == [] and len(again["skipped"]) == 2
    # A run killed after its last checkpoint (no sweep_run.json yet) is resumed, not started again.
    seed1 = Path(sweep.runs[1].config.out)
    (seed1 / "sweep_run.json").unlink()
    rows = (seed1 / "validation.csv").read_text()
    resumed = run_train_sweep(sweep, progress=False)
    assert resumed["ran"] == ["sacgnn_h2_seed1"] and "resumed" in (seed1 / "sweep.log").read_text()
    assert (seed1 / "validation.csv").read_text() == rows  # no validation logged twice
    other = make_train_sweep({"train": {**tiny, "rl_episodes": 6}, "grid": {"seed": [0]}}, tmp_path / "runs")
    (Path(other.runs[0].config.out) / "sweep_run.json").unlink()
    with pytest.raises(ValueError, match="rl_episodes: 4 here, 6 asked"):
        run_train_sweep(other, progress=False)


def test_two_node_cluster_runs_chunks_on_both_nodes(tmp_path):
    """The README's cluster recipe on one machine: a head and a second node of
    one CPU each (ray.cluster_utils), and the sweep joins it by its address."""
    from ray.cluster_utils import Cluster

    ray.shutdown()  # the module's local instance: the cluster gets the machine
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        worker = cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        sweep = load_sweep(SMOKE)
        result = run_sweep(sweep, tmp_path / "sweep", address=cluster.address, progress=False)
        assert not ray.is_initialized()  # joined for the sweep, and left
        nodes = {cluster.head_node.node_id, worker.node_id}
        assert len(result.nodes) == 4 and set(result.nodes.values()) == nodes  # both nodes played chunks
        stored = [json.loads(p.read_text())["node_id"] for p in (tmp_path / "sweep" / "chunks").rglob("*.json")]
        assert set(stored) == nodes
        assert read_episodes(tmp_path / "sweep" / "sacgnn" / "episodes.jsonl").keys() == set(range(1000, 1010))
    finally:
        ray.shutdown()
        cluster.shutdown()
