"""Build each Action of a task: its call parsed, checked and bound into its node, its
start reference and align checked (the Builder's part for actions, build.py the rest)."""

from __future__ import annotations

from typing import Any

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.front import checks
from mpmlc.front.calls import call_on_line, parse_call, parse_sync
from mpmlc.front.locate import Locator
from mpmlc.front.model import Action, Call, SyncRef, new_action
from mpmlc.front.nodes import ActionNode
from mpmlc.front.source import Tag, TextMap, fast_span
from mpmlc.library.decl import LibraryDecl, MotionDecl


class ActionBuilder:
    """The action methods of `build.Builder`, which holds these fields."""

    locate: Locator
    sink: Sink
    fixes: list[tuple[int, int, str]]
    _entity_libraries: dict[str, LibraryDecl | None]
    _shapes: dict[str, Any]
    _clean: dict[Any, tuple[ActionNode | None, MotionDecl | None]]

    def actions(self, task: Any, names: checks.Names,
                ids: dict[str, tuple[Any, str]]) -> tuple[Action, ...]:
        actions: list[Action] = []
        earlier: dict[str, Action] = {}
        task_name = task.get("name")
        for element in task.iterchildren("Action"):
            action = self.action(element, task_name, names, ids, earlier)
            actions.append(action)
            if action.id is not None and action.id not in earlier:
                earlier[action.id] = action
        return tuple(actions)

    def action(self, element: Any, task: str, names: checks.Names,
               ids: dict[str, tuple[Any, str]], earlier: dict[str, Action]) -> Action:
        source = self.locate.source
        tag = self.locate.tag(element)
        # Locator.text without a second look-up of the tag
        content = None if tag is None or tag.empty else TextMap.content(source.text, tag.end)
        text = content.text if content is not None else (element.text or "")
        if tag is not None and content is not None and content.offsets is None \
                and "\n" not in text and source.on_one_line(tag.start, tag.end):
            # the common case, a one-line Action without references: every column is
            # the text's start column plus an index, with one line look-up for all
            file = source.file
            line, column = source.position(content.base)
            name_column = column - (tag.end - tag.start) + 1
            span = fast_span(file, line, name_column, line, name_column + len(tag.name))
            on_line: tuple[str, int, int] | None = (file, line, column)
        else:
            span = self.locate.element(element)
            on_line = None

        if on_line is not None and text in self._clean:
            # a text the plain path read before and found clean: the same call (made on
            # this line) and motion, and no diagnostics, as parse_call and check_call
            # would give; documents repeat their calls, and this skips both
            call: Call | None = call_on_line(self._shapes[text], *on_line)
            node, motion = self._clean[text]  # a node holds no span: the same value
        else:
            if on_line is not None:
                file, line, column = on_line

                def span_of(start: int, end: int) -> Span:
                    return fast_span(file, line, column + start, line,
                                     column + (end if end > start else start + 1))
            else:
                def span_of(start: int, end: int) -> Span:
                    if content is None:
                        return span
                    a = content.raw(start)
                    b = content.raw(end - 1) + 1 if end > start else a + 1
                    return source.span(a, max(b, a + 1))
            parsed = parse_call(text, span_of, self.sink, self._shapes, on_line)
            if content is not None and parsed.fixes:
                self.fixes.extend((content.raw(a), content.raw(b - 1) + 1, r)
                                  for a, b, r in parsed.fixes)
            call = parsed.call
            node, motion = self.check_call(call, names, text if parsed.plain else None) \
                if call is not None else (None, None)
        action_id = element.get("id")
        start = None
        value = element.get("start")
        if value is not None:
            start = self.start_ref(element, value, action_id, tag, content, on_line)
            if start is not None:
                start = self.check_sync(start, task, ids, earlier, action_id)
        align = element.get("align")
        if align is not None and (value is None or call is None
                                  or call.verb != "gesture"
                                  or (motion is not None and motion.phase_index(align) is None)):
            align_span = self.locate.attribute(element, "align")
            if value is None:
                self.sink.error(codes.BAD_ALIGN, "align needs start: the phase begins at the start "
                                "reference", align_span, hint='add start="ID:wN"')
            elif call is not None and call.verb != "gesture":
                self.sink.error(codes.BAD_ALIGN, f"align is for gestures; this action is a "
                                f"{call.verb}", align_span)
            elif motion is not None and motion.phase_index(align) is None:
                self.sink.error(codes.BAD_ALIGN,
                                f"'{motion.name}' has no phase '{align}'", align_span,
                                checks.did_you_mean(align, [p.name for p in motion.phases],
                                                    "phases"))
        return new_action(text.strip(), call, span, action_id, start, align, node)

    def start_ref(self, element: Any, value: str, action_id: str | None, tag: Tag | None,
                  content: TextMap | None, on_line: tuple[str, int, int] | None
                  ) -> SyncRef | None:
        """The start attribute's reference (parse_sync), its spans in the value's columns.
        `on_line`: the start tag lies on that line, and the action's text from that
        column at `content.base` (the tag's end)."""
        if on_line is not None and tag is not None and content is not None:
            # the usual tags, <Action id=".." start=".."> and <Action start="..">, are
            # compared, not scanned: a tag equals the text its values make only when
            # they are written as they read
            head = f' id="{action_id}" start="' if action_id is not None else ' start="'
            if tag.written(f'{head}{value}"'):
                where = (tag.offset(len(head)), tag.offset(len(head) + len(value)))
            else:
                where = tag.attributes.get("start", (0, 0))
            if where[1] - where[0] == len(value) > 0:  # as written: what the span gives
                file, line, column = on_line
                return parse_sync(value, None, self.sink,
                                  (file, line, column - (content.base - where[0])))
        value_span = self.locate.attribute(element, "start")
        if value_span.line == value_span.end_line and len(value) == (
                value_span.end_column - value_span.column):
            on_value = (value_span.file, value_span.line, value_span.column)
            return parse_sync(value, None, self.sink, on_value)

        def sync_span(a: int, b: int) -> Span:
            return self.locate.attribute(element, "start", a, b)
        return parse_sync(value, sync_span, self.sink)

    def check_call(self, call: Call, names: checks.Names,
                   text: str | None) -> tuple[ActionNode | None, MotionDecl | None]:
        """checks.check_call, skipped for a call whose values were already found clean
        (their diagnostics would differ only in the span, and there are none). The key is
        the call text when the plain path read it (same text, same values)."""
        key: Any = text if text is not None else (
            call.receiver, call.verb, tuple((a.name, type(a.value), a.value) for a in call.args))
        if key in self._clean:
            return self._clean[key]
        before = len(self.sink.diagnostics)
        node, motion = checks.check_call(call, names, self._entity_libraries, self.sink)
        if len(self.sink.diagnostics) == before:
            self._clean[key] = (node, motion)
        return node, motion

    def check_sync(self, ref: Any, task: str, ids: dict[str, tuple[Any, str]],
                   earlier: dict[str, Action], own_id: str | None) -> Any:
        if ref.action_id not in ids:
            self.sink.error(codes.UNKNOWN_ACTION_ID,
                            f"no action has the id '{ref.action_id}'", ref.span,
                            checks.did_you_mean(ref.action_id, list(earlier), "earlier ids "
                                                "in this task"))
            return None
        if ids[ref.action_id][1] != task:
            self.sink.error(codes.UNKNOWN_ACTION_ID, f"the action '{ref.action_id}' is in task "
                            f"'{ids[ref.action_id][1]}'; start refers to actions of the same "
                            "task", ref.span)
            return None
        target = earlier.get(ref.action_id)
        if target is None:
            what = "itself" if ref.action_id == own_id else "a later action"
            self.sink.error(codes.BAD_SYNC_REFERENCE,
                            f"start refers to {what} ('{ref.action_id}'); it must "
                            "refer to an earlier action of the task", ref.span)
            return None
        if ref.point == "word":
            call = target.call
            if call is not None and call.verb != "speak":
                self.sink.error(codes.BAD_SYNC_REFERENCE,
                                f"'{ref.action_id}' is a {call.verb}, not a speak: "
                                "it has no words", ref.span, hint="use start or end")
                return None
            if call is not None and call.args and isinstance(call.args[0].value, str):
                count = checks.word_count(call.args[0].value)
                if ref.word is not None and ref.word > count:
                    self.sink.error(codes.BAD_SYNC_REFERENCE,
                                    f"'{ref.action_id}' speaks {count} word"
                                    f"{'s' * (count != 1)}; there is no word {ref.word}",
                                    ref.span)
                    return None
        return ref
