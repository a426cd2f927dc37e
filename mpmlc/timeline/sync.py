"""When an action may begin: its start reference resolved against the task's other
actions (language.md section 3), as far as it can be known at this moment."""

from __future__ import annotations

from mpmlc.timeline.runs import NEVER, ActionRun


def waits(a: ActionRun, hinted_pass: bool) -> bool:
    """True when `a` certainly cannot begin yet, doing nothing: its start references an
    action that has not begun, or (without start) an earlier action has not ended. A
    cheap test, because kick asks it of every pending action of the task each time (a
    long task has hundreds). `hinted_pass`: aligned gestures have planned begin times."""
    ref = a.action.start
    if ref is None:
        return a.run.first_open() < a.index  # an earlier action has not ended
    if hinted_pass and a.action.align and not a.hinted and not a.cut:
        return False
    target = a.run.by_id.get(ref.action_id)
    return (target is not None and target is not a
            and (target.status == "pending" or target.status == "scheduled")
            and not target.cut and not (a.cut and a.run.resumed))


def ref_time(a: ActionRun) -> tuple[bool, float | None]:
    """(ready, time): when `a` (which has a start reference) may begin, if it can be known
    now; time None means at once, `NEVER` a word that was never said."""
    ref = a.action.start
    assert ref is not None
    target = a.run.by_id.get(ref.action_id)  # a dict, not a scan: kick is hot
    if target is None or target is a:
        return True, None
    if target.status in ("pending", "scheduled"):
        if target.cut or (a.cut and a.run.resumed):
            return True, None
        return False, None
    assert target.start is not None
    if ref.point == "start":
        return True, target.start + ref.offset
    if ref.point == "word":
        if target.words is None:
            point = target.predicted_end if target.status == "running" else target.end
            if point is None:
                return False, None
            return True, point + ref.offset
        index = ref.word or 1
        w = target.words.word_start(index) if index <= len(target.words.words) else None
        if w is None:
            w = target.predicted_end or target.end or target.start
        if target.cut and target.predicted_end is not None and w >= target.predicted_end:
            # the word was never said: the speech was cut by an interruption
            return (True, NEVER) if a.run.resumed else (False, None)
        return True, w + ref.offset
    # end
    if target.status == "ended":
        assert target.end is not None
        return True, target.end + ref.offset
    if target.verb in ("wait", "speak", "setStateParameter") and not target.cut \
            and target.predicted_end is not None:
        return True, target.predicted_end + ref.offset
    return False, None
