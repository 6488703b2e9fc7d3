"""The ``mjcrowd`` command: ``mjcrowd eval ...``."""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import os
import sys
import typing

from mjcrowd.config import (
    COLLISION_CHECKS,
    COLLISION_SOURCES,
    REWARDS,
    SCENARIOS,
    SPLIT_SEED_START,
    SPLIT_SIZE,
    WORLDS,
    EnvConfig,
)
from mjcrowd.policies.decision_rules import DECISION_RULES
from mjcrowd.policies.numerics import DEFAULT as NUMERICS_DEFAULT
from mjcrowd.policies.numerics import PRESETS as NUMERICS_PRESETS
from mjcrowd.rungs import TRAINED_ON

# The env flags are made from EnvConfig's scalar fields (int, float, bool,
# str), so a new field is a new flag with the config's own default. Nested
# configs (robot, orca, tracking, rewards) stay Python-only. Plain argparse,
# not tyro: the commands share these flags with policy and case flags, keep
# their short spellings (--humans) and report errors as `mjcrowd: error:`.
_ENV_FLAG_NAMES = {"n_humans": "humans"}  # field -> flag, where they differ
_ENV_CHOICES = {
    "scenario": SCENARIOS,
    "world": WORLDS,
    "reward": REWARDS,
    "collision_check": COLLISION_CHECKS,
    "collision_source": COLLISION_SOURCES,
}
_ENV_HELP = {
    "n_humans": "number of humans",
    "scenario": "where agents start and where they go",
    "world": "holonomic: CrowdNav's kinematic world; mujoco: the skid-steer robot in MuJoCo",
    "robot_visible": "humans see and avoid the robot",
    "reward": "paper: SH-SACGNN eq. 2; crowdnav: CrowdNav's",
    "time_limit": "episode time limit in s (24 = CrowdNav's 25, which ends at t >= 24)",
    "history_len": "history vectors per agent",
    "collision_check": "continuous: the motion made in the step; crowdnav: CrowdNav's check",
    "collision_source": "what ends an episode: auto = disc (holonomic) / either disc or contact (mujoco)",
    "dt": "control step in s",
    "circle_radius": "circle_crossing radius in m",
    "square_width": "square_crossing width in m",
}
_SCALAR_TYPES = (int, float, bool, str)
# Fields a --rung sets: their flags default to the rung's value (else the
# EnvConfig default, or the command's own default world), and a flag given
# overrides the rung.
_RUNG_FIELDS = ("world", "footprint", "actuation_delay", "observation_delay")
_ENV_HELP.update({
    "footprint": "the robot's disc is the chassis's circumscribed radius (≈ 0.42 m); success keeps 0.3 m",
    "actuation_delay": "s, a new next point reaches the tracking layer this late (whole 10 ms ticks)",
    "observation_delay": "s, the policy sees the world as it was this long ago (whole 0.05 s scans)",
})


def _env_fields() -> list[tuple[dataclasses.Field, type, str]]:
    """(field, type, flag dest) for every scalar EnvConfig field with a default."""
    hints = typing.get_type_hints(EnvConfig)
    return [
        (field, hints[field.name], _ENV_FLAG_NAMES.get(field.name, field.name))
        for field in dataclasses.fields(EnvConfig)
        if hints[field.name] in _SCALAR_TYPES and field.default is not dataclasses.MISSING
    ]


def _add_env_arguments(parser: argparse.ArgumentParser, default_world: str = "holonomic") -> None:
    from mjcrowd.rungs import rung_names

    group = parser.add_argument_group("env (mjcrowd.config.EnvConfig)")
    for field, kind, dest in _env_fields():
        flags = [f"--{dest.replace('_', '-')}"]
        if dest != field.name:  # the field's own name works too (--n-humans, as in training)
            flags.append(f"--{field.name.replace('_', '-')}")
        help_text = _ENV_HELP.get(field.name, f"EnvConfig.{field.name}")
        default = field.default
        if field.name in _RUNG_FIELDS:
            shown = default_world if field.name == "world" else field.default
            help_text += f" (default: the --rung's, else {shown})"
            default = None
        if kind is bool:
            group.add_argument(*flags, dest=dest, action=argparse.BooleanOptionalAction, default=default,
                               help=help_text)
        else:
            group.add_argument(*flags, dest=dest, type=kind, default=default,
                               choices=_ENV_CHOICES.get(field.name), help=help_text)
    group.add_argument("--randomised", action=argparse.BooleanOptionalAction, default=None,
                       help="per-case physics, RandomisationConfig's ranges (mujoco world) "
                            "(default: the --rung's, else off)")
    group.add_argument("--perception", action=argparse.BooleanOptionalAction, default=None,
                       help="humans through LiDAR, detector and tracker; AMCL-like pose (PerceptionConfig) "
                            "(default: the --rung's, else off)")
    group.add_argument("--rung", default=None, metavar="NAME",
                       help=f"a ladder rung's world and factors (mjcrowd.rungs): {', '.join(rung_names())}; "
                            "the flags above override it (default: none)")
    parser.set_defaults(default_world=default_world)


def _policy_uses_footprint(args) -> bool:
    """A rung's footprint for this policy: the true radius for ORCA and the
    straight policy, a trained policy's own radius (see mjcrowd.evaluation.ladder)."""
    if getattr(args, "policy", None) is None:
        return True
    from mjcrowd.evaluation.ladder import policy_footprint

    return policy_footprint(args.policy, _policy_kwargs(args))[0]


def _env_kwargs(args) -> dict:
    """EnvConfig arguments: the flags, over the --rung's values, over the defaults."""
    from mjcrowd.config import RandomisationConfig
    from mjcrowd.perception.config import PerceptionConfig
    from mjcrowd.rungs import for_policy, get_rung

    rung = None if getattr(args, "rung", None) is None else get_rung(args.rung)
    if rung is not None and getattr(args, "footprint", None) is None:
        rung = for_policy(rung, _policy_uses_footprint(args))
    base = {} if rung is None else rung.env_kwargs()
    kwargs = {}
    for field, _, dest in _env_fields():
        value = getattr(args, dest)
        if value is None and field.name in _RUNG_FIELDS:
            fallback = getattr(args, "default_world", "holonomic") if field.name == "world" else field.default
            value = base.get(field.name, fallback)
        kwargs[field.name] = value
    for name, flag, config in (("randomisation", "randomised", RandomisationConfig),
                               ("perception", "perception", PerceptionConfig)):
        on = getattr(args, flag, None)
        value = base.get(name) if on is None else (config() if on else None)
        if value is not None or name in base:
            kwargs[name] = value
    if rung is None and getattr(args, "footprint", None) is None and _is_trained(args):
        # A trained policy runs at the radius it was trained with (its checkpoint's
        # footprint), as on every rung; ORCA keeps the protocol's 0.3 m unless told.
        kwargs["footprint"] = _policy_uses_footprint(args)
    return kwargs


def _is_trained(args) -> bool:
    from mjcrowd.policies import TRAINED

    return getattr(args, "policy", None) in TRAINED


def _policy_kwargs(args) -> dict:
    from mjcrowd.policies import TRAINED

    if args.policy == "orca":
        return {"safety_space": args.safety_space}
    if args.policy in TRAINED:
        kwargs = {"n_humans": args.humans, "checkpoint": args.checkpoint}
        if args.trained_world != "holonomic":
            kwargs["trained_world"] = args.trained_world
        if args.deterministic:
            kwargs["deterministic"] = True
        # The kwargs identify a run (spec.json): a rule is recorded when given, or
        # when a shipped checkpoint deploys by another rule than its variant's
        # default, so a run of the default rule stays the run it was.
        rule, turn_cost = args.rule, args.turn_cost
        if rule is None and not args.deterministic:
            rule, turn_cost = _deploy_rule_if_not_default(args, turn_cost)
        if rule is not None:
            kwargs["rule"] = rule
        if turn_cost is not None:
            kwargs["turn_cost"] = turn_cost
        # Always recorded: runs with other numerics are other runs (run_dir refuses to mix them).
        kwargs["numerics"] = args.numerics
        return kwargs
    return {}


def _deploy_rule_if_not_default(args, turn_cost):
    """(rule, turn cost) of the shipped checkpoint's manifest entry where its
    deploy rule is not the variant's default; (None, turn_cost) otherwise."""
    from mjcrowd.policies import SACGNN_FAMILY
    from mjcrowd.policies.decision_rules import default_rule
    from mjcrowd.policies.networks import NetworkConfig
    from mjcrowd.policies.shipped import shipped_entry

    if args.policy not in SACGNN_FAMILY or args.checkpoint is not None:
        return None, turn_cost
    entry = shipped_entry(args.policy, args.humans, args.trained_world)
    rule = entry.get("deploy_rule")
    if rule is None or rule == default_rule(NetworkConfig(variant=args.policy).uses_selection):
        return None, turn_cost
    return rule, turn_cost if turn_cost is not None else entry.get("deploy_turn_cost")


# The flags that say where to run; with none of them, eval runs a shipped
# checkpoint on its deploy rung.
_WHERE_FLAGS = (*_RUNG_FIELDS, "randomised", "perception", "rung")


def take_deploy_rung(args) -> str | None:
    """``mjcrowd eval`` of a shipped checkpoint with no world, rung or factor
    flag: sets ``args.rung`` to the checkpoint's ``deploy_rung`` (the rung it
    was trained or fine-tuned on, see ``mjcrowd.policies.shipped``) and returns
    it; None where nothing changes (a flag given, ``--checkpoint``, or the
    deploy rung is the default world anyway)."""
    from mjcrowd.policies import TRAINED
    from mjcrowd.policies.shipped import shipped_entry

    if getattr(args, "policy", None) not in TRAINED or args.checkpoint is not None:
        return None
    if any(getattr(args, flag, None) is not None for flag in _WHERE_FLAGS):
        return None
    rung = shipped_entry(args.policy, args.humans, args.trained_world).get("deploy_rung")
    if rung is None or rung == args.default_world:
        return None
    args.rung = rung
    return rung


def eval_request(args):
    """What ``mjcrowd eval`` evaluates for its parsed arguments: ``(EvalSpec, case seeds)``.
    A sweep's cells (``mjcrowd.evaluation.sweep``) are made by this too."""
    from mjcrowd.evaluation.evaluate import EvalSpec, case_seeds

    take_deploy_rung(args)
    seeds = case_seeds(args.split, args.cases, args.seed_start)
    spec = EvalSpec(policy=args.policy, policy_kwargs=_policy_kwargs(args), env_kwargs=_env_kwargs(args))
    return spec, seeds


def parse_eval_args(argv: list[str]) -> argparse.Namespace:
    """``mjcrowd eval`` arguments, parsed and checked as the command does; a
    bad one raises ValueError (a sweep names the cell it came from)."""
    args = build_parser(_RaisingParser).parse_args(["eval", *argv])
    _check_args(args)
    return args


def _cmd_eval(args) -> int:
    from mjcrowd.evaluation.evaluate import evaluate
    from mjcrowd.evaluation.report import format_table

    deploy_rung = take_deploy_rung(args)
    if deploy_rung is not None:
        print(f"{args.policy} trained on {args.trained_world}: evaluating on its deploy rung {deploy_rung} "
              f"(training/checkpoints/manifest.json; --world or --rung chooses another)")
    spec, seeds = eval_request(args)
    env_kwargs = spec.env_kwargs
    _, summary = evaluate(spec, seeds, out_dir=args.out, workers=args.workers, progress=not args.quiet,
                          overwrite=args.overwrite)
    source = f"seeds {seeds[0]}-{seeds[-1]}" if args.seed_start is not None else f"{args.split} split"
    where = env_kwargs["world"] if args.rung is None else f"rung {args.rung}"
    label = f"{args.policy} ({where}, {args.humans} humans, {len(seeds)} cases, {source})"
    print(format_table([(label, summary)]))
    if args.out:
        print(f"wrote {os.path.join(args.out, 'episodes.jsonl')} and summary.json")
    return 0


def _cmd_gap(args) -> int:
    from mjcrowd.evaluation.evaluate import case_seeds
    from mjcrowd.evaluation.gap import run_gap
    from mjcrowd.evaluation.report import present_gap

    seeds = case_seeds(args.split, args.cases, args.seed_start)
    env_kwargs = _env_kwargs(args)
    world = env_kwargs.pop("world")
    if args.rung is not None and world != "mujoco":
        raise ValueError(f"gap compares the holonomic world with a MuJoCo rung; rung {args.rung!r} is in the "
                         f"{world} world (`mjcrowd ladder` runs every rung)")
    # The sim-to-real factors go to the MuJoCo side only; the holonomic
    # reference keeps the robot's body (footprint) and nothing else.
    mujoco_only = {k: env_kwargs.pop(k) for k in _GAP_MUJOCO_ONLY if k in env_kwargs}
    mujoco_only = {k: v for k, v in mujoco_only.items() if v is not None and v != 0}
    gap = run_gap(args.policy, _policy_kwargs(args), env_kwargs, seeds, args.out, args.workers,
                  progress=not args.quiet, overwrite=args.overwrite,
                  world_kwargs={"mujoco": mujoco_only} if mujoco_only else None)
    print(present_gap(gap, seeds, args.out))
    if args.out:
        print(f"wrote {args.out}/holonomic, {args.out}/mujoco and {args.out}/gap.json")
    return 0


_GAP_MUJOCO_ONLY = ("actuation_delay", "observation_delay", "randomisation", "perception")


def _cmd_ladder(args) -> int:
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
    env_kwargs = {k: v for k, v in _env_kwargs(args).items() if k not in _RUNG_FIELDS}
    rungs, mode = (factor_rungs(factors), "factors") if factors else (LADDER, "ladder")
    ladder = run_ladder(args.policy, _policy_kwargs(args), env_kwargs, seeds, args.out, rungs=rungs,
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


def _cmd_video(args) -> int:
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

    policy = make_policy(args.policy, **_policy_kwargs(args))
    env = CrowdNavEnv(**_env_kwargs(args))  # with --perception/--rung real the frames show what it sees
    try:
        recording = record_episode(env, policy, seed, args.out, camera=args.camera, fps=args.fps,
                                   case=args.case, width=args.width, height=args.height)
    finally:
        env.close()
    print(f"wrote {recording.path}: {recording.frames} frames at {recording.fps:g} fps, case {args.case} "
          f"(seed {seed}), outcome {recording.record.outcome} at {recording.record.nav_time:.2f} s")
    return 0


def _cmd_plot(args) -> int:
    from mjcrowd.env import CrowdNavEnv
    from mjcrowd.evaluation.run_dir import usable_dir
    from mjcrowd.policies import make_policy
    from mjcrowd.viz.plots import make_figures

    seed = _case_seed(args)
    policies = {}
    for name in args.policies:
        # "sh-sacgnn@mujoco": the shipped checkpoint fine-tuned in that world.
        args.policy, _, trained_world = name.partition("@")
        args.trained_world = trained_world or "holonomic"
        label = f"{args.policy} (tuned in {trained_world})" if trained_world else args.policy
        policies[label] = make_policy(args.policy, **_policy_kwargs(args))
    usable_dir(args.out)
    env = CrowdNavEnv(**_env_kwargs(args))
    paths = make_figures(env, policies, seed, args.out, case=args.case, step=args.step)
    env.close()
    for label, path in paths.items():
        print(f"{label}: {path}")
    return 0


def _cmd_report(args) -> int:
    from mjcrowd.evaluation.report import write_report

    report = write_report(args.dir, baseline=args.baseline)
    print(report.text)
    for skipped in report.skipped:
        print(f"mjcrowd: skipped {skipped}", file=sys.stderr)
    print(report.describe())
    return 1 if report.skipped and not args.skip_bad else 0


def _cmd_sweep(args) -> int:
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


def _at_least_one(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _add_case_arguments(parser: argparse.ArgumentParser, policy_required: bool = True) -> None:
    names = "orca, straight, sh-sacgnn, h-sacgnn, sacgnn, sarl or rgl"
    parser.add_argument("--policy", required=policy_required,
                        help=names if policy_required else f"{names} (default: none; or --policies)")
    parser.add_argument("--safety-space", type=float, default=0.0, help="ORCA safety space in m")
    parser.add_argument("--checkpoint", default=None, help="trained policies: checkpoint file (default: the shipped one)")
    parser.add_argument("--trained-world", default="holonomic", choices=TRAINED_ON,
                        help="trained policies: the shipped checkpoint trained (fine-tuned) in this world or on "
                             "this ladder rung (e.g. holonomic+footprint)")
    parser.add_argument("--rule", default=None, choices=DECISION_RULES,
                        help="SACGNN family: how it decides (mjcrowd.policies.decision_rules): selection (m samples, "
                             "the selection network's best; SH-SACGNN only), mean (the actor's mean action) or "
                             "turn-aware (selection less --turn-cost per radian off the robot's velocity) (default: "
                             "a shipped checkpoint's deploy_rule, else selection for SH-SACGNN, mean for the others)")
    parser.add_argument("--turn-cost", type=float, default=None,
                        help="the turn-aware rule's score per radian of turn (default: the shipped checkpoint's "
                             "deploy_turn_cost, else decision_rules.DEFAULT_TURN_COST)")
    parser.add_argument("--deterministic", action="store_true",
                        help="trained policies: the same as --rule mean")
    parser.add_argument("--numerics", default=NUMERICS_DEFAULT, choices=tuple(NUMERICS_PRESETS),
                        help="trained policies: portable (float64, next point on a 0.1 mm grid: the same episodes "
                             "on any x86 CPU) or fast (float32, as trained)")
    parser.add_argument("--cases", type=int, default=500, help="number of consecutive cases")
    parser.add_argument("--split", default="test", choices=tuple(SPLIT_SEED_START),
                        help="val (seeds 0-99), test (1000-1499) or train (2000+)")
    parser.add_argument("--seed-start", type=int, default=None,
                        help="evaluate seeds S..S+cases-1 instead of a split (default: the split's)")
    parser.add_argument("--workers", type=_at_least_one, default=min(2, os.cpu_count() or 1),
                        help="worker processes (results do not depend on it)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


class _HelpFormatter(argparse.HelpFormatter):
    """Every flag's help ends with its default, unless it says it already."""

    @staticmethod
    def _has_default(action: argparse.Action) -> bool:
        return bool(action.option_strings) and not action.required and action.default not in (None, argparse.SUPPRESS)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "(default" in text or not self._has_default(action):
            return text
        return f"{text} (default: %(default)s)".strip()

    def _format_action(self, action: argparse.Action) -> str:
        if not action.help and self._has_default(action):  # a flag without help still shows its default
            action = copy.copy(action)
            action.help = "(default: %(default)s)"
        return super()._format_action(action)


class _Parser(argparse.ArgumentParser):
    """The CLI's parser; sub-commands inherit it (argparse's parser_class)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        # One line, as the commands' own refusals, instead of the full usage.
        self.exit(2, f"mjcrowd: error: {message} (`{self.prog} --help` lists the options)\n")


class _RaisingParser(_Parser):
    """The CLI's parser for arguments that come from a file (a sweep's cells): errors raise."""

    def error(self, message: str):
        raise ValueError(message)


def build_parser(parser_class: type[_Parser] = _Parser) -> argparse.ArgumentParser:
    parser = parser_class(prog="mjcrowd", description="Robot navigation in crowds: benchmark CLI.")
    sub = parser.add_subparsers(dest="command", required=True)

    ev = sub.add_parser("eval", help="evaluate a policy on the CrowdNav test cases")
    _add_case_arguments(ev)
    ev.add_argument("--out", default=None,
                    help="directory for spec.json, episodes.jsonl and summary.json; the same run there resumes, "
                         "another is refused (default: none, nothing written)")
    ev.add_argument("--overwrite", action="store_true", help="replace another run in --out instead of refusing")
    _add_env_arguments(ev)
    ev.set_defaults(func=_cmd_eval)

    gap = sub.add_parser("gap", help="the same policy and cases in the holonomic and the MuJoCo world")
    _add_case_arguments(gap)
    gap.add_argument("--out", default=None,
                     help="directory for both runs (holonomic/, mujoco/) and gap.json; the same run there resumes, "
                          "another is refused (default: none, nothing written)")
    gap.add_argument("--overwrite", action="store_true", help="replace another run in --out instead of refusing")
    _add_env_arguments(gap)
    gap.set_defaults(func=_cmd_gap)
    video = sub.add_parser("video", help="render an episode off-screen to MP4 (MuJoCo world)")
    _add_case_arguments(video)
    video.add_argument("--case", type=int, default=0, help="case index within the split (or from --seed-start)")
    video.add_argument("--camera", default="top_down", help="top_down or chase")
    video.add_argument("--fps", type=float, default=None,
                       help="frames per second of simulated time, played in real time (default 25; "
                            "a frame every whole number of 10 ms control ticks: 100, 50, 25, 20, 10, 4 ...)")
    video.add_argument("--width", type=int, default=640)
    video.add_argument("--height", type=int, default=480)
    video.add_argument("--out", required=True, help="output .mp4 file")
    # --perception (perception in the loop, drawn over the scene) is an env flag, as on every command.
    _add_env_arguments(video, default_world="mujoco")
    video.set_defaults(func=_cmd_video)

    plot = sub.add_parser("plot", help="paper-style figures (trajectories, attention, sampled points) for one case")
    _add_case_arguments(plot, policy_required=False)
    plot.add_argument("--policies", nargs="+", default=None,
                      help="policies to compare (default: --policy); NAME@mujoco: the MuJoCo-fine-tuned checkpoint")
    plot.add_argument("--case", type=int, default=0, help="case index within the split (or from --seed-start)")
    plot.add_argument("--step", type=int, default=None,
                      help="step for the attention and sample figures (default: the closest approach)")
    plot.add_argument("--out", required=True, help="output directory")
    _add_env_arguments(plot)
    plot.set_defaults(func=_cmd_plot)

    ladder = sub.add_parser("ladder", help="the sim-to-real ladder: every rung (or single factors) on the same cases")
    _add_case_arguments(ladder)
    ladder.add_argument("--out", default=None,
                        help="directory for OUT/<rung>/ (the files of eval), ladder.json, ladder.txt and ladder.png; "
                             "the same run there resumes, another is refused (default: none, nothing written)")
    ladder.add_argument("--overwrite", action="store_true", help="replace other runs in --out instead of refusing")
    ladder.add_argument("--factors", default=None, metavar="LIST",
                        help="comma-separated footprint, delay, randomised, perception: each alone on bare-mujoco, "
                             "one at a time, instead of the ladder (default: the ladder)")
    _add_env_arguments(ladder)
    ladder.set_defaults(func=_cmd_ladder)
    for action in ladder._actions:  # on the ladder --footprint says which radius the rungs take
        if action.dest == "footprint":
            action.help = ("--footprint: the true radius on the footprint rungs even for a policy trained at 0.3 m "
                           "(a stress test); --no-footprint: 0.3 m everywhere (default: ORCA and straight take "
                           "the true radius, a trained policy its checkpoint's)")

    sweep = sub.add_parser("sweep", help="a grid of eval cells from a TOML file, as Ray tasks (local or a cluster)")
    sweep.add_argument("spec", help="the sweep's TOML file (e.g. sweeps/smoke.toml; format in mjcrowd.evaluation.sweep)")
    sweep.add_argument("--out", default=None,
                       help="directory for OUT/<cell>/ (the files of eval), sweep.csv and the finished chunks; "
                            "the same sweep there resumes, another is refused (default: the spec's out, "
                            "else outputs/sweeps/<spec file name>)")
    sweep.add_argument("--overwrite", action="store_true", help="replace another sweep in --out instead of refusing")
    sweep.add_argument("--cpus", type=_at_least_one, default=None,
                       help="CPUs of the local Ray instance, one per task (default: every core)")
    sweep.add_argument("--address", default=None, metavar="auto|HOST:PORT",
                       help="join a running Ray cluster (`ray start --head`) instead of starting a local one "
                            "(default: none, local)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(func=_cmd_sweep)

    report = sub.add_parser("report", help="Tables I and II, the gap table and the ladder tables from a directory's runs")
    report.add_argument("--dir", default="outputs/eval", help="directory whose */gap.json (and */ladder.json) to gather")
    report.add_argument("--baseline", default=None, metavar="NAME",
                        help="compare every policy with this one, case by case: a row label or a policy name "
                             "(default: none, the SACGNN family with each other)")
    report.add_argument("--skip-bad", action="store_true",
                        help="exit 0 even if some files could not be read; they are listed either way "
                             "(default: exit 1)")
    report.set_defaults(func=_cmd_report)
    return parser


def _check_args(args) -> None:
    """Refusals that need no env or policy built, so they come first."""
    from mjcrowd.policies import TRAINED

    if getattr(args, "policies", "absent") is None:  # plot: --policy alone
        if args.policy is None:
            raise ValueError("plot needs --policy or --policies")
        args.policies = [args.policy]
    if getattr(args, "checkpoint", None) is not None:
        names = getattr(args, "policies", None) or [args.policy]
        if not any(name.partition("@")[0] in TRAINED for name in names):
            raise ValueError(f"--checkpoint is for the trained policies ({', '.join(TRAINED)}); "
                             f"{', '.join(names)} {'takes' if len(names) == 1 else 'take'} none")
    _check_rule_args(args)
    if hasattr(args, "case"):
        _case_seed(args)


def _check_rule_args(args) -> None:
    """--rule and --turn-cost: for the SACGNN family only, and --deterministic agrees."""
    from mjcrowd.policies import SACGNN_FAMILY, VALUE_BASED

    rule, turn_cost = getattr(args, "rule", None), getattr(args, "turn_cost", None)
    if getattr(args, "deterministic", False) and rule not in (None, "mean"):
        raise ValueError(f"--deterministic is --rule mean; --rule {rule} asks for another rule (pass one of them)")
    if turn_cost is not None and rule not in (None, "turn-aware"):
        raise ValueError(f"--turn-cost is for --rule turn-aware, not --rule {rule}")
    given = [flag for flag, value in (("--rule", rule), ("--turn-cost", turn_cost)) if value is not None]
    if not given:
        return
    names = [name.partition("@")[0] for name in (getattr(args, "policies", None) or [args.policy])]
    value_based = [name for name in names if name in VALUE_BASED]
    if value_based:
        raise ValueError(f"{' and '.join(given)}: {', '.join(value_based)} take{'s' if len(value_based) == 1 else ''} "
                         f"no decision rule (the planner takes the action of highest value)")
    if not any(name in SACGNN_FAMILY for name in names):
        raise ValueError(f"{' and '.join(given)} {'is' if len(given) == 1 else 'are'} for {', '.join(SACGNN_FAMILY)}; "
                         f"{', '.join(names)} {'takes' if len(names) == 1 else 'take'} none")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        _check_args(args)
        return args.func(args)
    except ValueError as error:
        print(f"mjcrowd: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # an output path that cannot be written, a file that cannot be read
        where = f": {error.filename}" if error.filename else ""
        print(f"mjcrowd: error: {error.strerror or error}{where}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
