"""Every notebook of docs/examples runs from the first cell to the last (nbclient, a real
kernel), and each object shows itself as a picture or a page."""

from __future__ import annotations

import os

import pytest

from tests.support import ROOT

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = sorted((ROOT / "docs" / "examples").glob("*.ipynb"))


def _run(path):
    nb = nbformat.read(path, as_version=4)
    env = {"PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)  # the kernel imports this tree's etkb
    try:
        nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}}).execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return nb


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_every_notebook_runs_without_an_error(path):
    nb = _run(path)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not [o for o in cell.outputs if o.output_type == "error"], cell.source


def test_the_first_steps_show_each_object_as_a_picture_or_a_page():
    nb = _run(ROOT / "docs" / "examples" / "first-steps.ipynb")
    shown = [o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.outputs
             if o.output_type == "execute_result"]
    field, decision, picture, rule, kb, episode, match = shown
    assert field["image/svg+xml"].startswith("<svg") and ">16</text>" in field["image/svg+xml"]
    assert "<b>walk: the robot to 6</b>" in decision["text/html"]
    assert "skipped as occupied: 2" in decision["text/html"]
    svg = picture["image/svg+xml"]
    assert "#b8322c" in svg and "<title>the robot</title>" in svg and "marker-end" in svg
    assert "row 3: robot 1 ball 12 -&gt; <u>6-2</u>-5" in rule["text/html"]
    assert "tiers, the best first: {6, 2} &gt; {5}" in rule["text/html"]
    assert "211 (" in kb["text/html"] and "rules per robot home" in kb["text/html"]
    assert match["text/html"].startswith("<iframe srcdoc=") and "match-log" in match["text/html"]
    # the greedy episode from robot 1, ball 12: the paths drawn, the ball scored
    svg = episode["image/svg+xml"]
    assert "<title>episode: 4 steps (goal)</title>" in svg
    assert svg.count("<polyline") == 2 and 'stroke-dasharray="5 3"' in svg


def test_an_episode_draws_where_the_robot_and_the_ball_went():
    from etkb.field import Field
    from etkb.learner.algorithm.env import HalfFieldEnv
    from etkb.learner.algorithm.mdp import HalfFieldMDP

    env = HalfFieldEnv(HalfFieldMDP(Field(), occupied=frozenset({6})))
    assert "no episode yet" in env._repr_svg_() and "<polyline" not in env._repr_svg_()
    env.reset(options={"robot": 1, "ball": 12})
    assert "episode: 0 steps" in env._repr_svg_() and "<polyline" not in env._repr_svg_()
    env.step(env.mdp.action_to(1, 2))
    env.step(env.mdp.action_to(2, 7))
    assert env.episode == ((1, 12), (2, 12), (7, 12))
    svg = env._repr_svg_()
    assert "<title>episode: 2 steps</title>" in svg
    # the robot's line goes through the middles of homes 1, 2 and 7; the ball stayed
    assert '<polyline points="22,32 66,32 110,76"' in svg and svg.count("<polyline") == 1
    assert 'data-home="6" x="44" y="54" width="44" height="44" fill="#b8322c"' in svg
    env.reset(options={"robot": 5, "ball": 10})
    assert env.episode == ((5, 10),)


def test_a_picture_of_a_home_off_the_field_is_refused():
    from etkb.field import Field
    from etkb.pictures import field_svg

    with pytest.raises(ValueError, match="robot must be a home 1..16 of the field"):
        Field().picture(robot=17)
    with pytest.raises(ValueError, match="width must be a whole number 1..100"):
        field_svg(0, 4)
