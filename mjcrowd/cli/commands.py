"""One handler per ``mjcrowd`` sub-command: read the request, call the library, print."""

from __future__ import annotations

import os
import sys

from mjcrowd.config import SPLIT_SEED_START, SPLIT_SIZE
from mjcrowd.evaluation.request import (
    RUNG_FIELDS,
    check_values,
    env_kwargs,
    policy_kwargs,
    request_from_values,
)

def cmd_eval(args) -> int:
    from mjcrowd.evaluation.evaluate import evaluate
    from mjcrowd.evaluation.report import format_table

    request = request_from_values(args)
    if request.deploy_rung is not None:
        print(f"{args.policy} trained on {args.trained_world or 'holonomic'}: evaluating on its deploy rung "
              f"{request.deploy_rung} (training/checkpoints/manifest.json; --world or --rung chooses another)")
    spec, seeds = request.spec, list(request.seeds)
    _, summary = evaluate(spec, seeds, out_dir=args.out, workers=args.workers, progress=not args.quiet,
                          overwrite=args.overwrite)
    source = f"seeds {seeds[0]}-{seeds[-1]}" if args.seed_start is not None else f"{args.split} split"
    where = spec.env_kwargs["world"] if request.rung is None else f"rung {request.rung}"
    label = f"{args.policy} ({where}, {args.humans} humans, {len(seeds)} cases, {source})"
    print(format_table([(label, summary)]))
    if args.out:
        print(f"wrote {os.path.join(args.out, 'episodes.jsonl')} and summary.json")
    return 0


def cmd_gap(args) -> int:
    from mjcrowd.evaluation.evaluate import case_seeds
    from mjcrowd.evaluation.gap import run_gap
    from mjcrowd.evaluation.report import present_gap

    seeds = case_seeds(args.split, args.cases, args.seed_start)
    env = env_kwargs(args)
    world = env.pop("world")
    if args.rung is not None and world != "mujoco":
        raise ValueError(f"gap compares the holonomic world with a MuJoCo rung; rung {args.rung!r} is in the "
                         f"{world} world (`mjcrowd ladder` runs every rung)")
    # The sim-to-real factors go to the MuJoCo side only; the holonomic
    # reference keeps the robot's body (footprint) and nothing else.
    mujoco_only = {k: env.pop(k) for k in _GAP_MUJOCO_ONLY if k in env}
    mujoco_only = {k: v for k, v in mujoco_only.items() if v is not None and v != 0}
    gap = run_gap(args.policy, policy_kwargs(args), env, seeds, args.out, args.workers,
                  progress=not args.quiet, overwrite=args.overwrite,
                  world_kwargs={"mujoco": mujoco_only} if mujoco_only else None)
    print(present_gap(gap, seeds, args.out))
    if args.out:
        print(f"wrote {args.out}/holonomic, {args.out}/mujoco and {args.out}/gap.json")
    return 0


_GAP_MUJOCO_ONLY = ("actuation_delay", "observation_delay", "randomisation", "perception")


def cmd_ladder(args) -> int:
    from mjcrowd.evaluation.evaluate import case_seeds
    from mjcrowd.evaluation.ladder import run_ladder
    from mjcrowd.evaluation.report import present_ladder
    from mjcrowd.rungs import LADDER, factor_rungs, parse_factors

    given = [f"--{name.replace('_', '-')}" for name in ("world", "actuation_delay", "observation_delay",
                                                         "randomised", "perception", "rung")
             if getattr(args, name) is not None]
    if given:
        raise ValueError(f"the ladder's rungs set the world and the factors; {', '.join(given)} "
                         f"{'is' if len(given) == 1 else 'are'} not taken (--factors runs single factors)")
    factors = parse_factors(args.factors)
    seeds = case_seeds(args.split, args.cases, args.seed_start)
    env = {k: v for k, v in env_kwargs(args).items() if k not in RUNG_FIELDS}
    rungs, mode = (factor_rungs(factors), "factors") if factors else (LADDER, "ladder")
    ladder = run_ladder(args.policy, policy_kwargs(args), env, seeds, args.out, rungs=rungs,
                        footprint=args.footprint, workers=args.workers, progress=not args.quiet,
                        overwrite=args.overwrite, mode=mode)
    print(present_ladder(ladder, args.out))
    if args.out:
        print(f"wrote {args.out}/<rung>/, {os.path.join(args.out, 'ladder.json')} and ladder.png")
    return 0


def _case_seed(args) -> int:
    """The seed of --case: within --split, or counted from --seed-start."""
    if args.case < 0:
        raise ValueError(f"case must be >= 0, got {args.case}")
    if args.seed_start is not None:
        return args.seed_start + args.case
    size = SPLIT_SIZE.get(args.split)
    if size is not None and args.case >= size:
        raise ValueError(f"the {args.split} split has {size} cases (0-{size - 1}), case {args.case} requested")
    return SPLIT_SEED_START[args.split] + args.case


def cmd_video(args) -> int:
    seed = _case_seed(args)
    # Imported here, and first: the GL backend (MUJOCO_GL) is chosen before
    # anything imports mujoco, and only for this command.
    from mjcrowd.viz import gl

    try:
        gl.check_rendering()
    except RuntimeError as error:
        print(f"mjcrowd: error: {error}", file=sys.stderr)
        return 1
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.policies import make_policy
    from mjcrowd.viz.render import record_episode

    policy = make_policy(args.policy, **policy_kwargs(args))
    env = CrowdNavEnv(**env_kwargs(args))  # with --perception/--rung real the frames show what it sees
    try:
        recording = record_episode(env, policy, seed, args.out, camera=args.camera, fps=args.fps,
                                   case=args.case, width=args.width, height=args.height)
    finally:
        env.close()
    print(f"wrote {recording.path}: {recording.frames} frames at {recording.fps:g} fps, case {args.case} "
          f"(seed {seed}), outcome {recording.record.outcome} at {recording.record.nav_time:.2f} s")
    return 0


def cmd_plot(args) -> int:
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.evaluation.run_dir import usable_dir
    from mjcrowd.policies import make_policy
    from mjcrowd.viz.plots import make_figures

    seed = _case_seed(args)
    policies = {}
    for name in args.policies:
        # "sh-sacgnn@mujoco": the shipped checkpoint fine-tuned in that world.
        args.policy, _, trained_world = name.partition("@")
        args.trained_world = trained_world or None
        label = f"{args.policy} (tuned in {trained_world})" if trained_world else args.policy
        policies[label] = make_policy(args.policy, **policy_kwargs(args))
    usable_dir(args.out)
    env = CrowdNavEnv(**env_kwargs(args))
    paths = make_figures(env, policies, seed, args.out, case=args.case, step=args.step)
    env.close()
    for label, path in paths.items():
        print(f"{label}: {path}")
    return 0


def cmd_report(args) -> int:
    from mjcrowd.evaluation.report import write_report

    report = write_report(args.dir, baseline=args.baseline)
    print(report.text)
    skipped = list(report.skipped)
    if args.html:
        from mjcrowd.evaluation.report.html import write_page

        page = write_page(args.dir, baseline=args.baseline)
        skipped += [entry for entry in page.skipped if entry not in skipped]  # the page also reads eval runs
        for warning in page.warnings:
            print(f"mjcrowd: warning: {warning}", file=sys.stderr)
    for entry in skipped:
        print(f"mjcrowd: skipped {entry}", file=sys.stderr)
    print(report.describe() + (f"; wrote {page.path}" if args.html else ""))
    return 1 if skipped and not args.skip_bad else 0


def cmd_sweep(args) -> int:
    from mjcrowd.evaluation.report import format_sweep_table
    from mjcrowd.evaluation.sweep import default_out, load_sweep, run_sweep

    sweep = load_sweep(args.spec)
    out = args.out or default_out(sweep)
    result = run_sweep(sweep, out, cpus=args.cpus, address=args.address, overwrite=args.overwrite,
                       progress=not args.quiet)
    print(format_sweep_table(result.summaries))
    print(f"wrote {os.path.join(out, '<cell>')}/ ({len(result.summaries)} cells) and "
          f"{os.path.join(out, 'sweep.csv')}; {len(result.ran)} chunks played, {len(result.skipped)} on file")
    return 0


def check_args(args) -> None:
    """Refusals that need no env or policy built, so they come first."""
    if getattr(args, "policies", "absent") is None:  # plot: --policy alone
        if args.policy is None:
            raise ValueError("plot needs --policy or --policies")
        args.policies = [args.policy]
    if getattr(args, "policy", None) is not None or getattr(args, "policies", None):
        check_values(args)
    if hasattr(args, "case"):
        _case_seed(args)


HANDLERS = {"eval": cmd_eval, "gap": cmd_gap, "video": cmd_video, "plot": cmd_plot, "ladder": cmd_ladder,
            "sweep": cmd_sweep, "report": cmd_report}
