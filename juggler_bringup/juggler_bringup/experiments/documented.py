"""The figures docs/results.md documents for ``juggler experiment all``, beside measured ones.

docs/results.md's table "Figures of `juggler experiment all`" has one row per figure: its name
in backticks, the figure of ``all --quick`` and that of the full experiment, each naming the
commit it was measured at. ``all`` prints what it measured beside both.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Iterable, Mapping

#: docs/results.md of the source tree this package sits in (juggler_bringup/juggler_bringup/..)
DOCS_RESULTS = Path(__file__).resolve().parents[3] / 'docs' / 'results.md'
_ROW = re.compile(r'^\|\s*`(?P<name>[a-z_0-9.]+)`\s*\|(?P<quick>[^|]*)\|(?P<full>[^|]*)\|')


def documented_figures(path: Path) -> dict[str, tuple[str, str]]:
    """figure name -> (``all --quick`` text, full-run text) from the table rows of ``path``.

    A missing file gives no figures (``all`` then prints the measured ones alone).
    """
    if not path.is_file():
        return {}
    out = {}
    for line in path.read_text().splitlines():
        match = _ROW.match(line)
        if match:
            out[match['name']] = (match['quick'].strip(), match['full'].strip())
    return out


def comparison_lines(measured: Mapping[str, str], documented: Mapping[str, tuple[str, str]],
                     quick: bool) -> Iterable[str]:
    """One line per figure: measured, then the documented one of the same kind of run and the
    other kind's; figures documented but not measured are listed as such."""
    kind, other = ('quick', 'full') if quick else ('full', 'quick')
    width = max((len(k) for k in [*measured, *documented]), default=10)
    for name, value in measured.items():
        quick_text, full_text = documented.get(name, ('-', '-'))
        same, different = (quick_text, full_text) if quick else (full_text, quick_text)
        yield (f'  {name:<{width}}  now {value:<16}  docs ({kind}) {same or "-"}; '
               f'({other}) {different or "-"}')
    for name in documented:
        if name not in measured:
            yield f'  {name:<{width}}  not measured (its experiment failed or left it out)'
