"""The CLI's parser, built from the request model's flags.

Plain argparse, not tyro: the commands share the evaluation flags
(``mjcrowd.evaluation.request.EVAL_FLAGS``) with their own, keep their short
spellings (``--humans``) and report errors as ``mjcrowd: error:``.
"""

from __future__ import annotations

import argparse
import copy

from mjcrowd.evaluation.request import CASE_FLAGS, ENV_FLAGS, RUN_FLAGS, Flag


class HelpFormatter(argparse.HelpFormatter):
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


class Parser(argparse.ArgumentParser):
    """The CLI's parser; sub-commands inherit it (argparse's parser_class)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        # One line, as the commands' own refusals, instead of the full usage.
        self.exit(2, f"mjcrowd: error: {message} (`{self.prog} --help` lists the options)\n")


def _at_least(minimum: int):
    def parse(text: str) -> int:
        value = int(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    parse.__name__ = "int"  # argparse names the type in its messages
    return parse


def add_flag(group, flag: Flag, help_text: str | None = None, required: bool = False) -> None:
    """One request flag as an argparse option (same dest, type and default)."""
    kwargs = {"dest": flag.name, "default": flag.default, "help": help_text or flag.help}
    if flag.metavar:
        kwargs["metavar"] = flag.metavar
    if flag.switch:
        group.add_argument(*flag.options, action="store_true", **kwargs)
    elif flag.kind is bool:
        group.add_argument(*flag.options, action=argparse.BooleanOptionalAction, **kwargs)
    elif flag.repeat:
        group.add_argument(*flag.options, action="append", **kwargs)
    else:
        kind = _at_least(flag.minimum) if flag.kind is int and flag.minimum is not None else flag.kind
        group.add_argument(*flag.options, type=kind, choices=flag.choices, required=required, **kwargs)


def add_case_arguments(parser: argparse.ArgumentParser, policy_required: bool = True) -> None:
    for flag in CASE_FLAGS + RUN_FLAGS:
        if flag.name == "policy":
            help_text = flag.help if policy_required else f"{flag.help} (default: none; or --policies)"
            add_flag(parser, flag, help_text, required=policy_required)
        else:
            add_flag(parser, flag)


def add_env_arguments(parser: argparse.ArgumentParser, default_world: str = "holonomic") -> None:
    group = parser.add_argument_group("env (mjcrowd.config.EnvConfig)")
    for flag in ENV_FLAGS:
        help_text = flag.help.replace("else the command's own", f"else {default_world}") if flag.name == "world" \
            else flag.help
        add_flag(group, flag, help_text)
    parser.set_defaults(default_world=default_world)


def _add_out(parser, what: str) -> None:
    parser.add_argument("--out", default=None, help=f"directory for {what}; the same run there resumes, another is "
                                                    "refused (default: none, nothing written)")
    parser.add_argument("--overwrite", action="store_true", help="replace another run in --out instead of refusing")


def build_parser(parser_class: type[Parser] = Parser) -> argparse.ArgumentParser:
    parser = parser_class(prog="mjcrowd", description="Robot navigation in crowds: benchmark CLI.")
    sub = parser.add_subparsers(dest="command", required=True)

    ev = sub.add_parser("eval", help="evaluate a policy on the CrowdNav test cases")
    add_case_arguments(ev)
    _add_out(ev, "spec.json, episodes.jsonl and summary.json")
    add_env_arguments(ev)

    gap = sub.add_parser("gap", help="the same policy and cases in the holonomic and the MuJoCo world")
    add_case_arguments(gap)
    _add_out(gap, "both runs (holonomic/, mujoco/) and gap.json")
    add_env_arguments(gap)

    video = sub.add_parser("video", help="render an episode off-screen to MP4 (MuJoCo world)")
    add_case_arguments(video)
    video.add_argument("--case", type=int, default=0, help="case index within the split (or from --seed-start)")
    video.add_argument("--camera", default="top_down", help="top_down or chase")
    video.add_argument("--fps", type=float, default=None,
                       help="frames per second of simulated time, played in real time (default 25; "
                            "a frame every whole number of 10 ms control ticks: 100, 50, 25, 20, 10, 4 ...)")
    video.add_argument("--width", type=int, default=640)
    video.add_argument("--height", type=int, default=480)
    video.add_argument("--out", required=True, help="output .mp4 file")
    # --perception (perception in the loop, drawn over the scene) is an env flag, as on every command.
    add_env_arguments(video, default_world="mujoco")

    plot = sub.add_parser("plot", help="paper-style figures (trajectories, attention, sampled points) for one case")
    add_case_arguments(plot, policy_required=False)
    plot.add_argument("--policies", nargs="+", default=None,
                      help="policies to compare (default: --policy); NAME@mujoco: the MuJoCo-fine-tuned checkpoint")
    plot.add_argument("--case", type=int, default=0, help="case index within the split (or from --seed-start)")
    plot.add_argument("--step", type=int, default=None,
                      help="step for the attention and sample figures (default: the closest approach)")
    plot.add_argument("--out", required=True, help="output directory")
    add_env_arguments(plot)

    ladder = sub.add_parser("ladder", help="the sim-to-real ladder: every rung (or single factors) on the same cases")
    add_case_arguments(ladder)
    _add_out(ladder, "OUT/<rung>/ (the files of eval), ladder.json, ladder.txt and ladder.png (another ladder "
                     "there, other rungs or factors included, is refused)")
    ladder.add_argument("--factors", default=None, metavar="LIST",
                        help="comma-separated footprint, delay, randomised, perception: each alone on bare-mujoco, "
                             "one at a time, instead of the ladder (default: the ladder)")
    add_env_arguments(ladder)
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
    sweep.add_argument("--cpus", type=_at_least(1), default=None,
                       help="CPUs of the local Ray instance, one per task (default: every core)")
    sweep.add_argument("--address", default=None, metavar="auto|HOST:PORT",
                       help="join a running Ray cluster (`ray start --head`) instead of starting a local one "
                            "(default: none, local)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")

    report = sub.add_parser("report", help="Tables I and II, the gap table and the ladder tables from a directory's runs")
    report.add_argument("--dir", default="outputs/eval", help="directory whose */gap.json (and */ladder.json) to gather")
    report.add_argument("--baseline", default=None, metavar="NAME",
                        help="compare every policy with this one, case by case: a row label or a policy name "
                             "(default: none, the SACGNN family with each other)")
    report.add_argument("--html", action="store_true",
                        help="also write DIR/index.html: the tables, ladder plots, media and a case browser, "
                             "one page that opens from disk (default: report.md and figures only)")
    report.add_argument("--skip-bad", action="store_true",
                        help="exit 0 even if some files could not be read; they are listed either way "
                             "(default: exit 1)")
    return parser
