"""The videos (``*.mp4``) and figures (``*.png``, from ``mjcrowd plot``) under
a report's directory, each with the policy and the test case its path names.

Paths are all there is to go on: ``mjcrowd video --out`` and ``mjcrowd plot
--out`` take any name, and ``make video`` names them
``<policy>_<world>_h<humans>_case<N>_<camera>.mp4`` and
``<world>_case<N>/trajectory_<policy>.png``.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from mjcrowd.evaluation.records import LADDER_FIGURE_FILE

# The report's own figures: shown in their sections, not as a policy's.
REPORT_FIGURES = {"gap.png", LADDER_FIGURE_FILE}
CASE = re.compile(r"case(\d+)")


@dataclasses.dataclass(frozen=True)
class Media:
    path: str  # relative to the report's directory, with /
    kind: str  # "video" or "figure"
    policy: str | None  # the policy its path names, None when it names none (or several, e.g. trajectories.png)
    case: int | None  # the test case its path names


def _policy_in(path: str, policies: list[str]) -> str | None:
    """The longest policy name in ``path`` that stands between separators
    ("sh-sacgnn" in "figures/trajectory_sh-sacgnn.png", not "h-sacgnn")."""
    for name in sorted(policies, key=len, reverse=True):
        if re.search(rf"(?:^|[/_]){re.escape(name)}(?=$|[-_./@ ])", path):
            return name
    return None


def find_media(directory: str | Path, policies: list[str], skip: tuple[str, ...] = ()) -> list[Media]:
    """Every video and figure below ``directory`` (but not the report's own
    figures, nor anything under the folders in ``skip``), by path."""
    directory = Path(directory)
    found = []
    for kind, pattern in (("video", "*.mp4"), ("figure", "*.png")):
        for path in directory.rglob(pattern):
            rel = path.relative_to(directory).as_posix()
            if path.name in REPORT_FIGURES or rel.split("/")[0] in skip:
                continue
            case = CASE.search(rel)
            found.append(Media(rel, kind, _policy_in(rel, policies), int(case.group(1)) if case else None))
    return sorted(found, key=lambda m: m.path)
