"""The README's figures are the shipped runs' metrics, to the digits printed (tests/readme_figures.py)."""

from __future__ import annotations

from tests.readme_figures import README, figures, printed


def test_every_marked_readme_figure_is_what_the_runs_give(cdlc_runs: dict) -> None:
    metrics = {"cdlc": cdlc_runs["dmtp"].metrics, "cdlc-rigid": cdlc_runs["rigid"].metrics}
    marked = figures(README.read_text())
    assert len(marked) >= 5
    stale = [f"{source}:{key} README {shown}, run {printed(float(metrics[source][key]), digits)}"
             for shown, digits, source, key in marked if printed(float(metrics[source][key]), digits) != shown]
    assert not stale, "run `python -m tests.readme_figures`: " + "; ".join(stale)
