"""The results page (``mjcrowd report --html``): what it holds, what it says
about bad input, and how it looks in a real browser.

The browser tests drive Debian's Chromium through Selenium and its
chromium-driver (``.ci/run`` installs both); where either is missing they are
skipped with that reason. The page is opened from disk with the browser's
network off, as a reader who downloaded the folder would.
"""

import json
import re
import shutil
import time

import numpy as np
import pytest

from mjcrowd.cli import main
from mjcrowd.evaluation.report.html import PAGE_FILE, write_page

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
VIDEO = "video/orca_mujoco_h5_case0_top_down.mp4"
FIGURE = "figures/holonomic_case0/trajectory_orca.png"
CASE_FLAGS = ["--humans", "5", "--cases", "2", "--split", "test", "--workers", "1"]


def _tiny_video(path) -> None:
    """A 1 s mp4 made with imageio (what `mjcrowd video` writes, without rendering)."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True)
    frames = [np.full((64, 64, 3), 10 * i, dtype=np.uint8) for i in range(10)]
    imageio.mimwrite(path, frames, fps=10, codec="libx264", macro_block_size=16)


def _figure(path) -> None:
    from matplotlib.figure import Figure

    path.parent.mkdir(parents=True)
    fig = Figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [0, 1])
    fig.savefig(path, dpi=50)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """Two gap runs (ORCA, straight) and a one-factor ladder on 2 test cases, a video and a figure."""
    root = tmp_path_factory.mktemp("page")
    assert main(["gap", "--policy", "orca", "--safety-space", "0", *CASE_FLAGS, "--out", str(root / "orca_h5")]) == 0
    assert main(["gap", "--policy", "straight", *CASE_FLAGS, "--out", str(root / "straight_h5")]) == 0
    assert main(["ladder", "--policy", "orca", "--safety-space", "0", *CASE_FLAGS, "--factors", "delay",
                 "--out", str(root / "orca_h5_delay")]) == 0
    _tiny_video(root / VIDEO)
    _figure(root / FIGURE)
    assert main(["report", "--dir", str(root), "--html"]) == 0
    return root


def test_page_holds_every_section_with_its_rows(run_dir):
    html = (run_dir / PAGE_FILE).read_text()
    for section in ("headline", "ladder", "paper", "gap", "social", "cases", "media"):
        assert f'<section id="{section}">' in html
    assert '<section id="scenarios">' not in html  # every run is circle crossing
    assert '<section id="problems"' not in html
    assert (run_dir / "assets" / "plotly.min.js").stat().st_size > 1_000_000
    # Offline: nothing is fetched from elsewhere.
    assert not re.search(r'(src|href)="(https?:)?//', html)
    cases = json.loads(re.search(r'<script type="application/json" id="case-data">(.*?)</script>', html, re.S)[1])
    assert [run["label"] for run in cases] == ["ORCA", "straight to goal"]
    assert [c["seed"] for c in cases[0]["cases"]] == [1000, 1001]
    assert set(cases[0]["cases"][0]["worlds"]) == {"holonomic", "mujoco"}
    # Case 0's media: the ORCA video and figure are ORCA's, not straight's.
    assert set(cases[0]["cases"][0]["media"]) == {VIDEO, FIGURE} and cases[1]["cases"][0]["media"] == []


def test_headline_plot_has_a_line_per_policy_with_its_intervals():
    from mjcrowd.evaluation.report.ladder_plots import headline_figures

    cells = {("A", 5, "holonomic"): (0.9, 100), ("A", 5, "mujoco"): (0.5, 100), ("A", 5, "real"): (0.4, 20),
             ("B", 5, "mujoco"): (0.7, 100), ("B", 5, "holonomic"): (1.0, 100), ("A", 10, "holonomic"): (0.8, 50)}
    figures = headline_figures(cells, ["holonomic", "mujoco", "real"])
    assert len(figures) == 1 and "5 humans" in figures[0][0]  # 10 humans has one rung only: nothing to plot
    a, b = figures[0][1].data
    assert (a.name, list(a.x), list(a.y)) == ("A", ["holonomic", "mujoco", "real"], [0.9, 0.5, 0.4])
    assert (b.name, list(b.x), list(b.y)) == ("B", ["holonomic", "mujoco"], [1.0, 0.7])  # the rung order, not the cells'
    # Wilson bounds: wider on 20 cases than on 100, and never past 1 (B at 1.0 has no upper arm).
    assert a.error_y.array[2] + a.error_y.arrayminus[2] > a.error_y.array[1] + a.error_y.arrayminus[1]
    assert b.error_y.array[0] == 0.0 and b.error_y.arrayminus[0] > 0
    assert "of 20 cases" in a.hovertext[2]


def test_empty_directory_is_refused_with_what_to_run(tmp_path, capsys):
    assert main(["report", "--dir", str(tmp_path), "--html"]) == 2
    assert "no gap.json or ladder.json" in capsys.readouterr().err
    with pytest.raises(ValueError, match="no readable run .* `mjcrowd gap`"):
        write_page(tmp_path)
    assert not (tmp_path / PAGE_FILE).exists()


def _copy(run_dir, tmp_path, names):
    for name in names:
        shutil.copytree(run_dir / name, tmp_path / name)
    return tmp_path


def test_torn_episodes_are_listed_on_the_page(run_dir, tmp_path, capsys):
    root = _copy(run_dir, tmp_path, ["orca_h5", "straight_h5"])
    episodes = root / "orca_h5" / "mujoco" / "episodes.jsonl"
    episodes.write_text(episodes.read_text()[:-40])  # a run cut short mid-line
    assert main(["report", "--dir", str(root), "--html"]) == 1
    assert f"skipped {episodes}: line 2 not an episode record" in capsys.readouterr().err
    html = (root / PAGE_FILE).read_text()
    assert '<section id="problems"' in html and f"Skipped <code>{episodes}</code>: line 2" in html


def test_runs_of_different_versions_are_named(run_dir, tmp_path, capsys):
    root = _copy(run_dir, tmp_path, ["orca_h5", "straight_h5"])
    for world in ("holonomic", "mujoco"):
        spec_path = root / "straight_h5" / world / "spec.json"
        spec = json.loads(spec_path.read_text())
        spec["identity"]["mjcrowd"] = "0.0.9"
        spec_path.write_text(json.dumps(spec))
    assert main(["report", "--dir", str(root), "--html"]) == 0
    err = capsys.readouterr().err
    assert "different mjcrowd versions (0.0.9: straight_h5; 0.1.0: orca_h5)" in err
    assert "different mjcrowd versions (0.0.9: straight_h5; 0.1.0: orca_h5)" in (root / PAGE_FILE).read_text()


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM or not CHROMEDRIVER:
        pytest.skip("no chromium and chromedriver on PATH (Debian: apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (the test extra)")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     "--window-size=1400,1800"):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    # The network off: the page must work from disk alone.
    driver.execute_cdp_cmd("Network.enable", {})
    driver.execute_cdp_cmd("Network.emulateNetworkConditions",
                           {"offline": True, "latency": 0, "downloadThroughput": 0, "uploadThroughput": 0})
    yield driver
    driver.quit()


def _wait(driver, script: str, timeout: float = 15.0):
    """The script's value once truthy, polling (None after ``timeout`` s)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = driver.execute_script(script)
        if value:
            return value
        time.sleep(0.1)
    return None


def _rows(driver, table_id: str) -> list[str]:
    return driver.execute_script(
        f"return Array.from(document.querySelectorAll('#{table_id} tbody tr')).map(r => r.cells[0].textContent)")


def test_page_in_a_real_browser(run_dir, browser, tmp_path):
    browser.get((run_dir / PAGE_FILE).as_uri())
    assert _wait(browser, "return document.readyState === 'complete'")
    # Plotly drew the ladder and the headline's plot (its JS came from assets/, offline).
    assert _wait(browser, "return document.querySelectorAll('#ladder .main-svg').length > 0")
    assert _wait(browser, "return document.querySelectorAll('#headline .main-svg').length > 0")
    assert _rows(browser, "table-headline") == ["ORCA", "straight to goal"]
    assert _rows(browser, "table-gap") == ["ORCA", "straight to goal"]
    assert _rows(browser, "table-paper-1")[:4] == ["ORCA", "ORCA", "straight to goal", "straight to goal"]
    assert _rows(browser, "table-ladder-1") == ["ORCA"]
    assert len(_rows(browser, "table-social")) == 6  # two gap runs in two worlds, and the ladder's two rungs
    # The case browser shows case 0 of ORCA: both worlds' outcomes, its video and figure.
    assert browser.execute_script("return document.querySelectorAll('#case-view tbody tr').length") == 2
    assert browser.execute_script("return document.querySelectorAll('#case-view video, #case-view img').length") == 2
    images = _wait(browser, "const i = Array.from(document.images); return i.every(x => x.complete) && i")
    assert images and len(images) >= 3  # gap.png, the figure in the gallery and in the case browser
    broken = browser.execute_script(
        "return Array.from(document.images).filter(i => i.naturalWidth === 0).map(i => i.src)")
    assert broken == []
    assert _wait(browser, "return Array.from(document.querySelectorAll('video')).every(v => v.readyState >= 1)")
    assert browser.execute_script("return document.querySelector('video').duration") > 0
    # Sorting a column reorders the rows.
    browser.execute_script("document.querySelector('#table-headline th').click()")
    browser.execute_script("document.querySelector('#table-headline th').click()")
    assert _rows(browser, "table-headline") == ["straight to goal", "ORCA"]
    errors = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
    assert errors == []
    shot = tmp_path / "report_page.png"
    assert browser.save_screenshot(str(shot)) and shot.stat().st_size > 10_000
