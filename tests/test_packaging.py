"""What the wheel ships: every Python package, the MJCF assets and the shipped
checkpoints. (.ci/install_check builds the wheel and uses it; this is the
fast half, with no venv.)"""

import json
from pathlib import Path

import pytest

from mjcrowd.resources import ASSETS_DIR, CHECKPOINT_DIR

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

ROOT = Path(__file__).resolve().parents[1]
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
# Data packages: shipped from folders outside mjcrowd/ under these names.
DATA_PACKAGES = {"mjcrowd.assets": "assets", "mjcrowd.checkpoints": "training/checkpoints"}


def _python_packages(top: str) -> set[str]:
    found = set()
    for init in (ROOT / top).rglob("__init__.py"):
        folder = init.parent.relative_to(ROOT)
        if folder.as_posix() not in DATA_PACKAGES.values():
            found.add(".".join(folder.parts))
    return found


def test_pyproject_lists_every_package():
    expected = _python_packages("mjcrowd") | _python_packages("training") | set(DATA_PACKAGES)
    assert {"mjcrowd", "mjcrowd.env", "mjcrowd.evaluation", "training"} <= expected
    listed = SETUPTOOLS["packages"]
    assert len(listed) == len(set(listed)), "a package listed twice"
    missing, stray = expected - set(listed), set(listed) - expected
    assert not missing, f"pyproject.toml [tool.setuptools] packages misses {sorted(missing)}"
    assert not stray, f"pyproject.toml lists packages with no folder: {sorted(stray)}"
    assert SETUPTOOLS["package-dir"] == DATA_PACKAGES


def _package_data(package: str) -> set[Path]:
    folder = ROOT / DATA_PACKAGES[package]
    return {p for pattern in SETUPTOOLS["package-data"][package] for p in folder.glob(pattern)}


def _data_files(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")
            if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts}


def test_package_data_patterns_cover_every_asset_and_checkpoint():
    for package, folder in DATA_PACKAGES.items():
        unshipped = _data_files(ROOT / folder) - _package_data(package)
        assert not unshipped, f"{package} would ship without {sorted(str(p.relative_to(ROOT)) for p in unshipped)}"


def test_resources_hold_the_assets_and_the_shipped_checkpoints():
    for name in ("scout_mini/scout_mini.xml", "scout_mini/scene.xml", "human/human.xml"):
        assert (ASSETS_DIR / name).is_file(), name
    entries = json.loads((CHECKPOINT_DIR / "manifest.json").read_text())["checkpoints"]
    files = {entry["file"] for entry in entries}
    assert "sh-sacgnn_h5.pt" in files
    for name in files:
        assert (CHECKPOINT_DIR / name).is_file(), name


def test_package_data_ships_the_report_page_templates():
    """mjcrowd report --html renders templates/ from the installed package."""
    folder = ROOT / "mjcrowd" / "evaluation" / "report"
    shipped = {p for pattern in SETUPTOOLS["package-data"]["mjcrowd.evaluation.report"] for p in folder.glob(pattern)}
    templates = set((folder / "templates").iterdir())
    assert {"page.html.j2", "page.css", "page.js"} <= {p.name for p in templates}
    assert templates <= shipped, f"would ship without {sorted(p.name for p in templates - shipped)}"
