"""The timeline as rows of text, for `mpmlc simulate` off a terminal and `--format tsv`.

On a terminal cli.py draws a table that wraps long cells; piped into grep or a file, one
event must be one line, whole. Both come from `timeline_rows`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mpmlc.timeline.types import Timeline

COLUMNS = ("time", "entity", "task", "action", "event", "detail")
_OWN = ("time", "entity", "task", "action", "event")
_OWN_SET = frozenset(_OWN)


def timeline_rows(trace: Iterable[dict[str, Any]]) -> list[tuple[str, ...]]:
    """One tuple of COLUMNS per trace event (already masked), the detail last.

    >>> timeline_rows([{"time": 0.5, "entity": "yuki", "task": "t", "action": None,
    ...                 "event": "start", "priority": 0, "x": 0.25}])
    [('0.500', 'yuki', 't', '', 'start', 'priority=0, x=0.250')]
    """
    rows: list[tuple[str, ...]] = []
    append = rows.append
    own = _OWN_SET
    for row in trace:
        # a row of five keys that has the five own ones has no detail
        detail = _detail((k, v) for k, v in row.items() if k not in own) \
            if len(row) > 5 else ""
        append((f"{row['time']:.3f}", str(row["entity"]), str(row["task"] or ""),
                str(row["action"] or ""), str(row["event"]), detail))
    return rows


def _detail(items: Iterable[tuple[str, Any]]) -> str:
    """The detail cell: ``key=value`` pairs, floats to three decimals."""
    return ", ".join([f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in items])


def trace_rows(timeline: Timeline, secrets: Iterable[str]) -> list[tuple[str, ...]]:
    """`timeline_rows` of the timeline's trace, masked (mpmlc/diagnostics/core.py).

    With nothing to mask the rows come from the events themselves, without their dicts
    (`TraceEvent.to_json`): the same cells, since the dict's first five values are the
    event's own fields and the rest its detail in order, unless the detail holds one of
    those five keys (then that event's dict is made).
    """
    from mpmlc.diagnostics.core import mask_all, ordered

    if ordered(secrets):
        return timeline_rows(mask_all(timeline.trace_json(), secrets))
    rows: list[tuple[str, ...]] = []
    append = rows.append
    own = _OWN_SET
    last, shown = math.nan, ""  # half the events have the time of the one before
    for event in timeline.events:
        more = event.detail
        if more and not own.isdisjoint(more):
            append(timeline_rows([event.to_json()])[0])
            continue
        detail = _detail(more.items()) if more else ""
        t = event.time
        if not (t == last and t > 0.0):  # (0.0 == -0.0, and they print apart)
            last, shown = t, f"{round(t, 6):.3f}"
        append((shown, str(event.entity), str(event.task or ""), str(event.action or ""),
                str(event.event), detail))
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
    cells = [COLUMNS, *rows]
    if not _six_cells(cells):
        return _plain_lines(cells, title)
    columns = list(zip(*cells))
    widths = [max(map(len, column)) for column in columns[:-1]]
    # one % format a line: %Ns and %-Ns pad to N characters as rjust and ljust do
    line = "%{}s  %-{}s  %-{}s  %-{}s  %-{}s  %s".format(*widths)
    if _any_break(map("".join, columns)):
        # _one_line maps one character to one, so it can run on each whole line: the
        # widths and the rstrip agree
        lines = [_one_line(line % r).rstrip() for r in cells]
    else:
        lines = [(line % r).rstrip() for r in cells]
    return "\n".join([title, *lines]) + "\n"


def _any_break(texts: Iterable[str]) -> bool:
    return any("\n" in t or "\t" in t or "\r" in t for t in texts)


def _six_cells(cells: list[tuple[str, ...]]) -> bool:
    return set(map(len, cells)) == {len(COLUMNS)}


def _plain_lines(cells: list[tuple[str, ...]], title: str) -> str:
    """`plain` cell by cell, for rows of another length than COLUMNS."""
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
    cells = [COLUMNS, *rows]
    text = "\n".join(map("\t".join, cells)) + "\n"
    # no cell holds a tab or a line break (then _one_line changes nothing): as many tabs
    # and line breaks as the joins made
    if _six_cells(cells) and text.count("\t") == 5 * len(cells) and \
            text.count("\n") == len(cells) and "\r" not in text:
        return text
    return "".join("\t".join(_one_line(c) for c in r) + "\n" for r in cells)
