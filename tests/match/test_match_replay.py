"""The replay page: self-contained, and drawn by a real headless browser."""

import json
import re
import shutil
import subprocess

import pytest

from etkb.match.play import play_match, write_match
from etkb.match.replay import replay_html
from etkb.match.sim import MatchConfig

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="chromium is not installed (Debian: apt-get install -y chromium); "
           "the replay page is not checked in a browser")


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("match")
    run = play_match(0, decider="kb", config=MatchConfig(ticks=80, teammates=1))
    return write_match(out, run), run


def test_the_page_loads_nothing_from_the_network(replay):
    paths, _ = replay
    page = paths["replay"].read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "@import" not in page and "url(" not in page


def test_the_page_embeds_the_whole_log(replay):
    paths, run = replay
    page = paths["replay"].read_text()
    data = re.search(r'<script id="match-log" type="application/json">(.*?)</script>', page,
                     re.S).group(1)
    assert json.loads(data) == json.loads(paths["log"].read_text())
    assert json.loads(paths["log"].read_text()) == json.loads(json.dumps(run.log))


@pytest.mark.parametrize("hostile", ["</script><b>", "<!--<script>", "a\u2028b\u2029c & <i>"])
def test_every_value_is_escaped_for_where_it_lands(hostile):
    """In the title (HTML text) and in the embedded log (JSON inside a script element)."""
    log = {"header": {"seed": 0, "deciders": [hostile]}, "ticks": [{"events": [hostile]}]}
    page = replay_html(log, title=hostile)
    assert hostile not in page and "<!--" not in page
    data = re.search(r'<script id="match-log" type="application/json">(.*?)</script>', page,
                     re.S).group(1)
    assert not set("<>&\u2028\u2029") & set(data) and json.loads(data) == log


def test_a_log_without_ticks_is_refused():
    with pytest.raises(ValueError, match="log must hold at least one tick"):
        replay_html({"header": {}, "ticks": []})


def _chromium(*args, tmp_path):
    profile = tmp_path / "profile"
    profile.mkdir(exist_ok=True)
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={profile}", "--virtual-time-budget=3000", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=90)


@needs_chromium
def test_the_browser_runs_the_page_script_to_the_end(replay, tmp_path):
    paths, _ = replay
    done = _chromium("--dump-dom", paths["replay"].as_uri() + "?t=20", tmp_path=tmp_path)
    assert 'data-drawn="yes"' in done.stdout, done.stderr[-2000:]
    assert "tick 20 of 79" in done.stdout
    assert "striker:" in done.stdout  # the decision card of our robot


@needs_chromium
def test_the_screenshot_shows_the_field_the_agents_and_the_shading(replay, tmp_path):
    import numpy as np
    from PIL import Image

    paths, _ = replay
    shot = tmp_path / "shot.png"
    _chromium(f"--screenshot={shot}", "--window-size=1300,800",
              paths["replay"].as_uri() + "?t=10", tmp_path=tmp_path)
    assert shot.exists(), "chromium wrote no screenshot"
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=np.int16).reshape(-1, 3)

    def share(rgb, tol=6):
        return float((np.abs(pixels - np.array(rgb)) <= tol).all(axis=1).mean())

    # Only the script paints these: the two shades of the place-home grid, our robots'
    # blue, the defenders' red. (The canvas itself has no background of its own.)
    assert share((0x33, 0x86, 0x41)) > 0.03
    assert share((0x2c, 0x76, 0x38)) > 0.03
    assert share((0x1f, 0x5f, 0xd1), tol=10) > 0.0002
    assert share((0xd0, 0x31, 0x2d), tol=10) > 0.0002
    # The membership shading tints some homes yellow-green.
    r, g, b = pixels.T
    assert ((r > 0x50) & (g > 0x90) & (b < 0x50)).any()


def test_one_tick_is_drawn_as_a_picture(replay, tmp_path):
    from PIL import Image

    from etkb.match.figure5 import draw_tick, telling_tick

    _, run = replay
    png = draw_tick(run.log, telling_tick(run.log), tmp_path / "figure5.png")
    assert Image.open(png).size[0] > 400
    with pytest.raises(ValueError, match="index must be a tick 0..79 of the log"):
        draw_tick(run.log, 80, tmp_path / "x.png")


@needs_chromium
def test_a_goal_is_seen_and_each_card_heads_with_what_the_robot_does(tmp_path):
    """A goal tick shows a banner across the field; cards head with the action taken."""
    import numpy as np
    from PIL import Image

    log = {"header": {"seed": 3, "deciders": ["kb"], "config": {"pitch": {
               "width": 68.0, "length": 52.5, "grid": [4, 4], "goal_width": 14.02}},
               "roster": [{"name": "striker", "team": "us", "role": "striker"}],
               "centres": [[0.0, 0.0]] * 16},
           "ticks": [{"t": 0, "attack": 0, "score": 1, "positions": [[50.0, 0.0], [52.0, 0.0]],
                      "homes": [3, 3], "memberships": [[0.0] * 16, [0.0] * 16], "owner": 0,
                      "events": ["goal"],
                      "decisions": [{"robot": 0, "view": {"robot": 3, "ball": 2, "occupied": []},
                                     "kind": "shoot", "robot_to": None, "ball_to": None,
                                     "rule": "kb rule 212", "explanation": "", "kb": "miss",
                                     "action": "runs at the ball"}]}]}
    page = tmp_path / "replay.html"
    page.write_text(replay_html(log), encoding="utf-8")
    dom = _chromium("--dump-dom", page.as_uri(), tmp_path=tmp_path).stdout
    assert "striker: runs at the ball" in dom and "decided: shoot" in dom
    assert "KB miss: learned kb rule 212, stored" in dom
    shot = tmp_path / "goal.png"
    _chromium(f"--screenshot={shot}", "--window-size=1300,800", page.as_uri(),
              tmp_path=tmp_path)
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=np.int16).reshape(-1, 3)
    banner = (np.abs(pixels - np.array((0xff, 0xe1, 0x4d))) <= 12).all(axis=1).mean()
    assert banner > 0.001  # the yellow GOAL letters (none are drawn without a goal)
