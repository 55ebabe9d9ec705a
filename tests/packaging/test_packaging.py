"""What a user installs: types that mypy sees, one top-level package, ``python -m etkb``."""

import subprocess
import sys
import textwrap

import pytest

USER_SCRIPT = """\
from etkb import Engine, paper_rules_path

engine: Engine = Engine.from_rule_file(paper_rules_path())
decision = engine.decide(1, 12, occupied=[2])
target: int | None = decision.robot_to
"""


def _mypy_strict(tmp_path, text):
    script = tmp_path / "user.py"
    script.write_text(textwrap.dedent(text))
    return subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental",
                           str(script)], capture_output=True, text=True, cwd=tmp_path)


def test_mypy_strict_sees_etkb_s_types_in_a_user_script(tmp_path):
    ok = _mypy_strict(tmp_path, USER_SCRIPT)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    # and the types are real, not Any: a wrong annotation is caught
    bad = _mypy_strict(tmp_path, USER_SCRIPT + "wrong: str = decision.robot_to\n")
    assert bad.returncode == 1 and "Incompatible types in assignment" in bad.stdout


def test_python_m_etkb_is_the_command_line():
    result = subprocess.run([sys.executable, "-m", "etkb", "--help"], capture_output=True,
                            text=True, check=False)
    assert result.returncode == 0 and "Usage:" in result.stdout


def test_version_is_kept_in_one_place():
    from importlib.metadata import version

    import etkb

    assert version("etkb") == etkb.__version__


@pytest.mark.parametrize("name", ["Engine", "KnowledgeBase", "explain", "lint_text"])
def test_the_top_level_names_load_on_first_use(name):
    import etkb

    assert name in etkb.__all__ and getattr(etkb, name) is not None


def test_the_wheel_holds_only_etkb_at_the_top_with_its_data(tmp_path):
    import zipfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w",
                    str(tmp_path), str(root)], check=True, capture_output=True, timeout=600)
    (wheel,) = tmp_path.glob("etkb-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert {n.split("/")[0] for n in names} == {"etkb", f"{wheel.name.split('-py')[0]}.dist-info"}
    for data in ("etkb/grammar/trace.lark", "etkb/rules/paper/tables.etr",
                 "etkb/rules/learned/4x4.etr", "etkb/templates/replay.html.j2",
                 "etkb/templates/report.html.j2", "etkb/learner/algorithm/core.py",
                 "etkb/py.typed", "etkb/studio/page.html"):
        assert data in names, data
    # the studio's editor ships in the wheel once `make studio` has built it
    built = (root / "etkb" / "studio" / "static" / "studio.js").is_file()
    assert ("etkb/studio/static/studio.js" in names) == built
    assert not any("node_modules" in n for n in names)
    assert any(n.endswith("dist-info/licenses/LICENSE") for n in names)
