"""The timeline as rows of text, for `mpmlc simulate` off a terminal and `--format tsv`.

On a terminal cli.py draws a table that wraps long cells; piped into grep or a file, one
event must be one line, whole. Both come from `timeline_rows`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

COLUMNS = ("time", "entity", "task", "action", "event", "detail")
_OWN = ("time", "entity", "task", "action", "event")


def timeline_rows(trace: Iterable[dict[str, Any]]) -> list[tuple[str, ...]]:
    """One tuple of COLUMNS per trace event (already masked), the detail last.

    >>> timeline_rows([{"time": 0.5, "entity": "yuki", "task": "t", "action": None,
    ...                 "event": "start", "priority": 0, "x": 0.25}])
    [('0.500', 'yuki', 't', '', 'start', 'priority=0, x=0.250')]
    """
    rows: list[tuple[str, ...]] = []
    for row in trace:
        detail = ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in row.items() if k not in _OWN)
        rows.append((f"{row['time']:.3f}", str(row["entity"]), str(row["task"] or ""),
                     str(row["action"] or ""), str(row["event"]), detail))
    return rows


def _one_line(text: str) -> str:
    return text.replace("\n", " ").replace("\t", " ").replace("\r", " ")


def plain(rows: list[tuple[str, ...]], title: str) -> str:
    """Aligned columns, one line per event, nothing wrapped or cut.

    >>> print(plain([("0.500", "yuki", "t", "", "start", "priority=0")], "timeline: 1 s"))
    timeline: 1 s
     time  entity  task  action  event  detail
    0.500  yuki    t             start  priority=0
    <BLANKLINE>
    """
    # _one_line maps one character to one, so it can run on each whole line (5,000 calls
    # for a 10-minute presentation instead of 30,000): the widths and the rstrip agree
    cells = [COLUMNS, *rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(COLUMNS) - 1)]
    lines = [title]
    for r in cells:
        head = [r[0].rjust(widths[0])] + [c.ljust(w) for c, w in zip(r[1:-1], widths[1:])]
        lines.append(_one_line("  ".join([*head, r[-1]])).rstrip())
    return "\n".join(lines) + "\n"


def tsv(rows: list[tuple[str, ...]]) -> str:
    """Tab-separated, a header line first (tabs and line breaks in cells become spaces).

    >>> tsv([("0.500", "yuki", "t", "", "start", "a\\tb")]).splitlines()[1]
    '0.500\\tyuki\\tt\\t\\tstart\\ta b'
    """
    return "".join("\t".join(_one_line(c) for c in r) + "\n" for r in [COLUMNS, *rows])
