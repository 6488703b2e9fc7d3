"""Every relative link in README.md and docs/ resolves.

A link is a Markdown link or image (``[text](target)``, ``![alt](target)``)
or an HTML ``<img src="target">``. External links (``http(s)://``,
``mailto:``) are skipped. A relative target must name a file or a directory
of the repository, from the page's own folder; a ``#anchor`` on a Markdown
page (or alone, on the page itself) must name one of its headings, spelt as
GitHub spells heading anchors. Links inside code (fenced blocks and
backticks) are text, not links.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

FENCE = re.compile(r"^(```|~~~).*?^\1", re.M | re.S)
CODE_SPAN = re.compile(r"(`+)(?!`).+?(?<!`)\1", re.S)
MARKDOWN_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^()\s>]+(?:\([^()\s]*\)[^()\s>]*)*)>?(?:\s+\"[^\"]*\")?\s*\)")
IMG_SRC = re.compile(r"<img\b[^>]*\bsrc\s*=\s*[\"']([^\"']+)[\"']", re.I)
EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.I)  # http:, https:, mailto:, ...
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*\s*$", re.M)


def pages() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]


def without_code(text: str) -> str:
    return CODE_SPAN.sub("", FENCE.sub("", text))


def links(text: str) -> list[str]:
    text = without_code(text)
    return MARKDOWN_LINK.findall(text) + IMG_SRC.findall(text)


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: markup dropped, lower case, punctuation
    removed (letters, digits, '_', '-' and spaces stay), spaces to '-'."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link keeps its text
    text = re.sub(r"<[^>]+>", "", text).replace("`", "").replace("*", "")
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for heading in HEADING.findall(FENCE.sub("", page.read_text())):
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def unresolved(page: Path) -> list[str]:
    """The links of ``page`` that name nothing, each with why."""
    bad = []
    for target in links(page.read_text()):
        if EXTERNAL.match(target):
            continue
        path, _, anchor = target.partition("#")
        resolved = (page.parent / path).resolve() if path else page
        try:
            resolved.relative_to(REPO)
        except ValueError:
            bad.append(f"{target} (outside the repository)")
            continue
        if not resolved.exists():
            bad.append(f"{target} (no such file or directory)")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            bad.append(f"{target} (no heading #{anchor} in {resolved.relative_to(REPO)})")
    return bad


def test_every_relative_link_resolves():
    bad = [f"{page.relative_to(REPO)}: {link}" for page in pages() for link in unresolved(page)]
    assert bad == [], "unresolved links:\n" + "\n".join(bad)


def test_the_check_finds_a_broken_link(tmp_path, monkeypatch):
    """The check can fail: a missing file, a missing heading and a broken
    image are reported; links in code and external ones are not."""
    monkeypatch.setattr(sys.modules[__name__], "REPO", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "page.md").write_text("# A page\n\n## Its part\n")
    (tmp_path / "README.md").write_text(
        "# Top\n[ok](docs/page.md#its-part) [ok](#top) [ok](docs/) [web](https://example.org/x)\n"
        "`[code](nowhere.md)`\n```\n[fenced](nowhere.md)\n```\n"
        "[gone](docs/gone.md) [no heading](docs/page.md#nope) <img src=\"docs/missing.png\">\n"
        "![figure](docs/figures/none.png) [up](../outside.md)\n")
    assert unresolved(tmp_path / "README.md") == [
        "docs/gone.md (no such file or directory)",
        "docs/page.md#nope (no heading #nope in docs/page.md)",
        "docs/figures/none.png (no such file or directory)",
        "../outside.md (outside the repository)",
        "docs/missing.png (no such file or directory)",
    ]


def test_slugs_are_githubs():
    assert slug("Tables I and II: every shipped policy, both worlds (500 test cases)") == \
        "tables-i-and-ii-every-shipped-policy-both-worlds-500-test-cases"
    assert slug("The runs that followed (K–S)") == "the-runs-that-followed-ks"
    assert slug("SARL and RGL: the field's value-based baselines, trained here") == \
        "sarl-and-rgl-the-fields-value-based-baselines-trained-here"
    assert slug("Fine-tuning on the `real` rung") == "fine-tuning-on-the-real-rung"
