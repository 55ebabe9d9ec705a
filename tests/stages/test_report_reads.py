"""The report says what its numbers mean: every term explained, values as a person reads
them, the knowledge base's rates against the straight line's with a word."""

import re

from etkb.learner.studies.experiments import _named
from etkb.stages.match import versus
from etkb.stages.report import GLOSSARY, plain_value, report_html, report_markdown, report_model


class _Stage:
    def __init__(self, key, title):
        self.key, self.title, self.glance = key, title, ()


SUMMARY = {"seed": 0, "quick": True, "seconds": {"a": 1.0},
           "stages": {"a": {"headline": [
               {"what": "ARI, MKFC (the paper's method)", "ours": 0.7, "paper": ""},
               {"what": "apart conditions: top-1 / exact ties / ceiling", "ours": "1/2",
                "paper": ""},
               {"what": "export then reimport identical", "ours": True, "paper": ""},
               {"what": "batch decisions per second", "ours": 9035561, "paper": ""}]}}}


def test_each_term_the_report_uses_is_explained_once_with_an_anchor():
    report = report_model(SUMMARY, [_Stage("a", "Stage 1")])
    terms = [t for t, _, _ in report.words]
    assert terms == ["ARI", "MKFC", "apart conditions", "top-1", "exact ties", "ceiling"]
    page = report_html(report)
    assert '<dt id="word-ari">ARI</dt><dd>adjusted Rand index' in page
    assert "GLIE" not in page  # a term the report does not use is not listed
    assert "- **MKFC**: multiple-kernel fuzzy c-means" in report_markdown(report)


def test_values_read_as_words_and_grouped_numbers():
    page = report_html(report_model(SUMMARY, [_Stage("a", "Stage 1")]))
    assert "<td>yes</td>" in page and "<td>True</td>" not in page
    assert "<td>9,035,561</td>" in page and "9035561" not in page
    assert (plain_value(False), plain_value(761), plain_value(0.5)) == ("no", "761", "0.5")


def test_every_abbreviation_of_the_pipeline_is_in_the_glossary():
    terms = {t for t, _ in GLOSSARY}
    assert {"ARI", "MKFC", "E&C", "GLIE", "apart conditions", "top-1", "exact ties",
            "ceiling", "goals per attack", "goals per match"} <= terms


def test_the_knowledge_base_against_the_straight_line_has_a_word():
    # the press line-up of the issue: kb 0.113 against straight 0.272 per attack
    word = versus(0.113, 0.272, 0.40, 1.10, ("keeper", "chaser", "marker"))
    assert word.startswith("the knowledge base scores less than the straight line per "
                           "attack and per match; the chaser stands in the ball's own home")
    # the mixed line-up: more per attack, fewer per match, and why
    word = versus(0.45, 0.40, 1.15, 1.20)
    assert word == ("the knowledge base scores more than the straight line per attack, less "
                    "than it per match: it plays 2.6 attacks a match, the straight line 3.0 "
                    "(its attacks are longer: routing around rivals through the homes takes "
                    "time)")


def test_plot_titles_name_the_algorithm_as_the_captions_do():
    from etkb.learner.studies.experiments import CONFIGS

    assert _named(CONFIGS["paper"]) == ("SARSA(λ)", "ε 0.1")
    assert _named(CONFIGS["glie-q-lambda"])[0] == "Q(λ)"
    assert not re.search(r"sarsa_lambda|q_lambda", " ".join(_named(CONFIGS["paper"])))


def test_the_list_of_etkb_files_names_only_files_that_exist(tmp_path):
    import json

    from etkb.files import OutputFolder, claim, discard

    with OutputFolder(tmp_path) as folder:
        for name in ("kept.txt", "scratch.sqlite"):
            claim(tmp_path / name).write_text("x")
        discard(tmp_path / "scratch.sqlite")
        folder.prune()
    listed = json.loads((tmp_path / "etkb-files.json").read_text())["files"]
    assert listed == ["kept.txt"]
