"""docs/results.md's table of `juggler experiment all` figures: parsed, each naming a commit."""

from __future__ import annotations

import re
from pathlib import Path

from juggler_bringup.experiments.documented import (
    DOCS_RESULTS,
    comparison_lines,
    documented_figures,
)

COMMIT = re.compile(r'\bat [0-9a-f]{7,40}\b')


def test_rows_are_read_by_figure_name(tmp_path: Path) -> None:
    doc = tmp_path / 'results.md'
    doc.write_text('| figure | quick | full |\n|---|---|---|\n'
                   '| `juggle.impacts` | 60 at abc1234 | 1000 at def5678 |\n'
                   '| prose row | 1 | 2 |\n')
    assert documented_figures(doc) == {'juggle.impacts': ('60 at abc1234', '1000 at def5678')}
    lines = list(comparison_lines({'juggle.impacts': '61', 'kicks.recovered': '4/4'},
                                  documented_figures(doc), quick=True))
    assert 'now 61' in lines[0] and '60 at abc1234' in lines[0] and '1000 at def5678' in lines[0]
    assert 'now 4/4' in lines[1] and 'docs (quick) -' in lines[1]
    assert documented_figures(tmp_path / 'missing.md') == {}


def test_every_documented_figure_names_its_commit() -> None:
    figures = documented_figures(DOCS_RESULTS)
    assert len(figures) >= 20, DOCS_RESULTS
    for name, (quick, full) in figures.items():
        for text in (quick, full):
            assert text == '-' or COMMIT.search(text), f'{name}: {text!r} names no commit'
