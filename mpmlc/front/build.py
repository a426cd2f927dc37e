"""Build the immutable model from a schema-valid tree, checking names and references.

The schema has checked the shape; this pass checks what it cannot: unique names,
references (tasks, perceptions, entities, action ids), the call text, sync references,
bindings, properties and resources. Every node gets the span it came from.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import field
from pathlib import Path
from typing import Any

from mpmlc.diagnostics import Code, Sink, Span, codes
from mpmlc.front import checks, resolve
from mpmlc.front.build_actions import ActionBuilder
from mpmlc.front.locate import Locator
from mpmlc.front.model import (
    Binding,
    Document,
    Entity,
    Perception,
    Property,
    Resource,
    StateParameter,
    Task,
)
from mpmlc.front.nodes import ActionNode
from mpmlc.library.decl import LibraryDecl, MotionDecl
from mpmlc.records import dataclass

ReadLibrary = Callable[[Path, Sink], "LibraryDecl | None"]

_SPLIT = re.compile(r"[^\s,]+")
_SECRET = re.compile(r"password|passwd|pwd|secret|token", re.IGNORECASE)
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?$")
MAX_PRIORITY = 10**9  # |priority|; larger is a typo or an attack (and int() has limits)
# property value ranges: a float32 glTF keeps millimetres up to 100 km; ten turns of yaw;
# speech from a slow 1 to an impossible 1000 words a minute
LIMITS = {"position": 1e5, "orientation": 3600.0, "speech_rate": 1000.0}
KNOWN_PROPERTIES = ("position", "orientation", "voice", "speech_rate", "agent_name",
                    "agent_pwd", "landmark_pos", "speechbase")


def is_secret(name: str) -> bool:
    """A password-like property name.

    >>> is_secret("agent_pwd"), is_secret("API_Token"), is_secret("voice")
    (True, True, False)
    """
    return bool(_SECRET.search(name))


# a Property start tag and the text after it, found in the raw text: a document that
# does not parse (or not yet) still has its credentials masked in the source lines shown
_PROPERTY_TEXT = re.compile(
    r"<Property\b[^<>]*?\bname\s*=\s*([\"'])([^\"'<>]*)\1[^<>]*>([^<]*)")
_REFERENCE = re.compile(r"&(#x[0-9A-Fa-f]{1,6}|#[0-9]{1,7}|lt|gt|amp|quot|apos);")


def textual_secrets(text: str) -> set[str]:
    """The values of password-like properties, read textually (before any parse): as
    written, stripped, and with character references decoded.

    >>> sorted(textual_secrets("<Property name='api_token' > a&amp;b</Propertyy>"))
    ['a&amp;b', 'a&b']
    """
    found = set()
    for m in _PROPERTY_TEXT.finditer(text):
        if is_secret(m.group(2)):
            raw = m.group(3).strip()
            if raw:  # html (2 to 5 ms to import) only for a document that has a secret
                from html import unescape
                found |= {raw, _REFERENCE.sub(lambda r: unescape(r.group(0)), raw)}
    return found


def numbers(text: str) -> list[tuple[str, int, int]]:
    """The tokens of a comma and/or space separated list, with their offsets.

    >>> [t for t, _, _ in numbers(" 70.0, 4.5 -20")]
    ['70.0', '4.5', '-20']
    """
    return [(m.group(0), m.start(), m.end()) for m in _SPLIT.finditer(text)]


def _finite(token: str) -> float | None:
    if not _NUMBER.match(token):
        return None
    value = float(token)
    return value if math.isfinite(value) else None


@dataclass
class Builder(ActionBuilder):
    locate: Locator
    sink: Sink
    roots: tuple[Path, ...]
    bundled: Path
    read_library: ReadLibrary | None
    fixes: list[tuple[int, int, str]] = field(default_factory=list)  # raw typographic fixes
    secrets: set[str] = field(default_factory=set)
    _libraries: dict[Path, LibraryDecl | None] = field(default_factory=dict)
    _resolved: dict[tuple[str, str], resolve.Resolution] = field(default_factory=dict)  # memo
    _entity_libraries: dict[str, LibraryDecl | None] = field(default_factory=dict)
    _shapes: dict[str, Any] = field(default_factory=dict)  # call text -> parsed shape
    # call values checked clean -> node and motion; the key is the text for a plain call
    # (whose shape is then in _shapes), else a tuple of the call's values
    _clean: dict[Any, tuple[ActionNode | None, MotionDecl | None]] = field(
        default_factory=dict)

    @property
    def file(self) -> str:
        return self.locate.source.file

    def duplicate(self, what: str, name: str, span: Span, first: Span) -> None:
        self.sink.error(codes.DUPLICATE_NAME, f"{what} '{name}' is declared twice", span,
                        hint=f"the first is at line {first.line}; names must be unique")

    # --- the document ----------------------------------------------------------------

    def document(self, root: Any, path: Path) -> Document:
        version = root.get("version", "")
        if version.strip() != "1.0":
            self.sink.error(codes.UNKNOWN_VERSION,
                            f"MPML3D version '{version}' is not known; mpmlc reads "
                            "version 1.0", self.locate.attribute(root, "version"),
                            hint='write version="1.0"')
        head = root.find("Head")
        container = head[0] if head is not None and len(head) else None
        while container is not None and not isinstance(container.tag, str):
            container = container.getnext()
        entities = self.entities(container) if container is not None else ()
        body = root.find("Body")
        perceptions, tasks, start = self.body(body, {e.name: e for e in entities})
        return Document(path=path, version=version, entities=entities,
                        perceptions=perceptions, tasks=tasks, start_immediately=start,
                        span=self.locate.element(root),
                        scene_name=container.get("name") if container is not None else None,
                        secrets=frozenset(self.secrets))

    # --- entities ---------------------------------------------------------------------

    def entities(self, container: Any) -> tuple[Entity, ...]:
        seen: dict[str, Span] = {}
        result = []
        for element in container.iterchildren("Entity"):
            name = element.get("name")
            span = self.locate.attribute(element, "name")
            if name in seen:
                self.duplicate("the entity", name, span, seen[name])
                continue
            seen[name] = span
            result.append(self.entity(element))
        return tuple(result)

    def entity(self, element: Any) -> Entity:
        kind = element.get("type")
        name = element.get("name")
        properties = tuple(self.property(p) for p in element.iterchildren("Property"))
        resources = tuple(Resource(r.get("type"), (r.text or "").strip(),
                                   self.locate.text_span(r))
                          for r in element.iterchildren("Resource"))
        values: dict[str, Any] = {}
        for p in properties:
            if p.name in values or p.name not in ("position", "orientation", "voice",
                                                  "speech_rate"):
                continue
            value = self.property_value(p)
            if value is not None:
                values[p.name] = value
        span = self.locate.element(element)
        if kind != "human":
            self.sink.note(codes.NO_HUMAN_ENTITY,
                           f"'{name}' has type '{kind}': a static prop (only "
                           "type=\"human\" is animated)", self.locate.attribute(element, "type"))
        model, library, library_span = self.resources(element, kind == "human", resources)
        decl = self.library(library, library_span) if kind == "human" and library else None
        seen: dict[str, Span] = {}
        parameters = []
        bound: dict[tuple[str, str], Span] = {}
        for p in element.iterchildren("StateParameter"):
            p_span = self.locate.attribute(p, "name")
            if p.get("name") in seen:
                self.duplicate("the state parameter", p.get("name"), p_span,
                               seen[p.get("name")])
                continue
            seen[p.get("name")] = p_span
            parameter = self.state_parameter(p, decl, bound, kind == "human")
            if parameter is not None:
                parameters.append(parameter)
        entity = Entity(type=kind, name=name, span=span,
                        resource_path=element.get("resourcePath"), resources=resources,
                        properties=properties, state_parameters=tuple(parameters),
                        model_path=model, library_path=library, **values)
        self._entity_libraries[name] = decl
        return entity

    def property(self, element: Any) -> Property:
        name = element.get("name")
        value = (element.text or "").strip()
        span = self.locate.text_span(element)
        if secret := is_secret(name):
            if value:
                self.secrets.add(value)
                self.sink.redact.add(value)
            self.sink.warning(codes.PASSWORD_PROPERTY,
                              f"'{name}' holds a credential: it is never copied into "
                              "any output, and it should not be in a document you share",
                              self.locate.attribute(element, "name"),
                              hint="keep credentials out of presentation files")
        elif name not in KNOWN_PROPERTIES:
            self.sink.note(codes.UNKNOWN_PROPERTY,
                           f"property '{name}' is not interpreted by mpmlc (kept as "
                           "metadata)", self.locate.attribute(element, "name"))
        return Property(name, value, span, secret)

    def property_value(self, p: Property) -> Any:
        if p.name == "voice":
            return p.value or None
        tokens = numbers(p.value)
        want = 3 if p.name == "position" else 1
        parsed = [_finite(t) for t, _, _ in tokens]
        if len(tokens) != want or any(v is None for v in parsed):
            words = {"position": "three numbers x, y, z in metres",
                     "orientation": "one number, the yaw in degrees",
                     "speech_rate": "one number, words per minute"}[p.name]
            self.sink.error(codes.BAD_PROPERTY,
                            f"the {p.name} '{p.value}' cannot be read: it must be "
                            f"{words}", p.span, hint={
                                "position": "for example 70.0, 4.5, -20.0",
                                "orientation": "for example 90",
                                "speech_rate": "for example 150"}[p.name])
            return None
        limit = LIMITS[p.name]
        if any(abs(v) > limit for v in parsed):  # type: ignore[arg-type]
            unit = {"position": "metres", "orientation": "degrees",
                    "speech_rate": "words per minute"}[p.name]
            self.sink.error(codes.BAD_PROPERTY,
                            f"the {p.name} '{p.value}' is out of range: at most "
                            f"{limit:g} {unit}" + (" from the origin" * (p.name == "position")),
                            p.span)
            return None
        if p.name == "position":
            return (float(parsed[0]), float(parsed[1]), float(parsed[2]))  # type: ignore[arg-type]
        value = float(parsed[0])  # type: ignore[arg-type]
        if p.name == "speech_rate" and value < 1:
            self.sink.error(codes.BAD_PROPERTY,
                            f"speech_rate must be at least 1 word per minute, not "
                            f"{value:g}", p.span, hint="for example 150")
            return None
        return value

    def priority(self, task: Any) -> int:
        """The task's priority (schema-checked as an integer), S216 when out of range."""
        text = task.get("priority", "0").strip()
        digits = text.lstrip("+-").lstrip("0")
        if len(digits) <= 10 and abs(int(text)) <= MAX_PRIORITY:
            return int(text)
        self.sink.error(codes.BAD_NUMBER,
                        f"priority {text[:12]}{'...' * (len(text) > 12)} is out of "
                        f"range: at most {MAX_PRIORITY:,} either way",
                        self.locate.attribute(task, "priority"),
                        hint="priorities only compare; small numbers like 0, 5, 10 will do")
        return 0

    def resources(self, element: Any, human: bool, resources: tuple[Resource, ...]
                  ) -> tuple[Path | None, Path | None, Span]:
        model_res = next((r for r in resources if r.type == "model"), None)
        motions_res = next((r for r in resources if r.type == "motions"), None)
        model: Path | None = None
        if model_res is not None:
            model = self.resolve(model_res.value, "model", model_res.span)
        elif element.get("resourcePath") is not None:
            model = self.resolve(element.get("resourcePath"), "model",
                                 self.locate.attribute(element, "resourcePath"))
        elif human:
            model = resolve.default_model(self.bundled)
        if not human:
            return model, None, self.locate.element(element)
        if motions_res is not None:
            return (model, self.resolve(motions_res.value, "motions", motions_res.span),
                    motions_res.span)
        return model, resolve.default_library(model, self.bundled), self.locate.element(element)

    def resolve(self, value: str, kind: str, span: Span) -> Path | None:
        found = resolve.resolve(value, self.roots, kind, self._resolved)
        if found.path is not None:
            return found.path
        what = "model" if kind == "model" else "motion library"
        if found.too_long:
            self.sink.error(codes.UNRESOLVED_RESOURCE, f"the {what} '{value[:60]}...' is not "
                            "found: its file name is too long for the file system", span,
                            hint="a file name has at most 255 bytes, a path 4095")
        elif found.escaped:
            self.sink.error(codes.RESOURCE_ESCAPE,
                            f"the {what} '{value}' leaves the document folder and "
                            "every resource folder", span,
                            hint="put the file beside the document or in a --resources folder")
        else:
            shape = ("<name>/<name>.glb, <name>.glb, .gltf or .vrm" if kind == "model"
                     else "<name>/library.xml or <name>.xml")
            self.sink.error(codes.UNRESOLVED_RESOURCE, f"the {what} '{value}' is not found", span,
                            hint=(f"looked for {shape} in " if resolve.is_bare(value)
                                  else "looked in ") + ", ".join(found.tried))
        return None

    def library(self, path: Path, span: Span) -> LibraryDecl | None:
        if self.read_library is None:
            return None
        if path not in self._libraries:
            scratch = Sink()
            decl = self.read_library(path, scratch)
            errors = scratch.errors
            if errors:
                first = errors[0]
                where = (f" (first: line {first.span.line}: {first.message})"
                         if first.span and first.span.line else f" (first: {first.message})")
                self.sink.error(codes.BAD_LIBRARY, f"the motion library {path.name} has "
                                f"{len(errors)} error{'s' * (len(errors) != 1)}{where}", span,
                                hint=f"run: mpmlc lint-phases {path}")
                decl = None
            self._libraries[path] = decl
        return self._libraries[path]

    def state_parameter(self, element: Any, decl: LibraryDecl | None,
                        bound: dict[tuple[str, str], Span], human: bool) -> StateParameter | None:
        name = element.get("name")
        span = self.locate.element(element)
        values = {k: _finite(element.get(k, "").strip()) for k in ("min", "max", "default")}
        for key, value in values.items():
            if value is None:  # 1e309 or 5000 digits read as infinity: no range at all
                self.sink.error(codes.BAD_NUMBER, f"state parameter '{name}': {key}="
                                f"'{element.get(key, '')[:40]}' is not a finite number",
                                self.locate.attribute(element, key),
                                hint="a state parameter's min, max and default are finite "
                                "numbers (at most about 1.8e308)")
        if None in values.values():
            return None
        low, high, default = (float(values[k] or 0.0) for k in ("min", "max", "default"))
        if not low <= default <= high:
            which = "min" if default < low else "max"
            self.sink.error(codes.MIN_DEFAULT_MAX,
                            f"state parameter '{name}': min <= default <= max does not "
                            f"hold ({low:g} <= {default:g} <= {high:g})",
                            self.locate.attribute(element, "default" if low <= high else "max"),
                            hint=f"move default inside {low:g}..{high:g}" if low <= high
                            else "min must not be above max" if which else None)
            return None
        kind = element.get("type")
        if kind == "int" and any(v != int(v) for v in (low, high, default)):
            self.sink.error(codes.BAD_NUMBER, f"state parameter '{name}' is an int but min, max or "
                            "default is not a whole number", span)
        bindings = []
        for b in element.iterchildren("BindParameter"):
            binding = self.binding(b, decl, bound, human)
            if binding is not None:
                bindings.append(binding)
        return StateParameter(name, kind, low, high, default, tuple(bindings), span)

    def binding(self, element: Any, decl: LibraryDecl | None,
                bound: dict[tuple[str, str], Span], human: bool) -> Binding | None:
        kind, motion_name, slot = (element.get(k) for k in ("type", "name", "slot"))
        span = self.locate.element(element)
        ok = True
        if kind not in ("gesture", "secondary"):
            self.sink.error(codes.BAD_BINDING_TYPE,
                            f"binding type '{kind}' is not known; it is gesture or "
                            "secondary", self.locate.attribute(element, "type"))
            ok = False
        mapping_text = element.get("mapping", "1, 0")
        coefficients = []
        tokens = numbers(mapping_text)
        if not tokens:
            self.sink.error(codes.BAD_MAPPING,
                            "the mapping is empty: it lists polynomial coefficients, "
                            "highest power first", self.locate.attribute(element, "mapping"),
                            hint='"5, 4" is 5x + 4; "1, 0" passes the value through')
            ok = False
        for token, start, end in tokens:
            value = _finite(token)
            if value is None:
                self.sink.error(codes.BAD_MAPPING, f"'{token}' in the mapping is not a number; the "
                                "mapping lists polynomial coefficients, highest power first",
                                self.locate.attribute(element, "mapping", start, end),
                                hint='"5, 4" is 5x + 4; "1, 0" passes the value through')
                ok = False
                break
            coefficients.append(value)
        key = (motion_name, slot)
        if key in bound:
            self.sink.error(codes.DUPLICATE_BINDING,
                            f"'{motion_name}' slot '{slot}' is already bound",
                            span, hint=f"the other binding is at line {bound[key].line}; "
                            "a slot takes one binding")
            ok = False
        else:
            bound[key] = span
        if ok and decl is not None and human:
            ok = self.binding_target(element, decl, kind, motion_name, slot)
        if not ok:
            return None
        return Binding(kind, motion_name, slot, tuple(coefficients), span)

    def binding_target(self, element: Any, decl: LibraryDecl, kind: str, motion_name: str,
                       slot: str) -> bool:
        motion = decl.motion(motion_name)
        if motion is None:
            self.sink.error(codes.UNKNOWN_MOTION,
                            f"the motion library has no motion '{motion_name}'",
                            self.locate.attribute(element, "name"),
                            checks.did_you_mean(motion_name, [m.name for m in decl.motions
                                                              if m.kind == kind], "motions"))
            return False
        if motion.kind != kind:
            self.sink.error(codes.NOT_A_GESTURE,
                            f"'{motion_name}' is a {motion.kind} motion but the binding "
                            f"has type '{kind}'", self.locate.attribute(element, "type"),
                            hint=f'write type="{motion.kind}"')
            return False
        if slot not in motion.slots():
            self.sink.error(codes.UNKNOWN_ADVERB, f"'{motion_name}' has no adverb '{slot}'",
                            self.locate.attribute(element, "slot"),
                            checks.did_you_mean(slot, list(motion.slots()), "adverbs"))
            return False
        return True

    # --- the body ----------------------------------------------------------------------

    def body(self, body: Any, entities: dict[str, Entity]
             ) -> tuple[tuple[Perception, ...], tuple[Task, ...], tuple[str, ...]]:
        if body is None:
            return (), (), ()
        perceptions: list[Perception] = []
        seen: dict[str, Span] = {}
        for element in body.iterchildren("Perception"):
            span = self.locate.attribute(element, "name")
            name = element.get("name")
            if name in seen:
                self.duplicate("the perception", name, span, seen[name])
                continue
            seen[name] = span
            perceptions.append(Perception(name, span))
        perception_names = tuple(p.name for p in perceptions)
        task_elements = list(body.iterchildren("Task"))
        task_names = [t.get("name") for t in task_elements]
        start = self.name_list(body, "startImmediately", task_names, codes.UNKNOWN_TASK, "task")
        # action ids are unique in the whole document; collect them first
        ids: dict[str, tuple[Any, str]] = {}  # id -> (its Action element, its task)
        for t in task_elements:
            for a in t.iterchildren("Action"):
                action_id = a.get("id")
                if action_id is None:
                    continue
                if action_id in ids:
                    self.duplicate("the action id", action_id, self.locate.attribute(a, "id"),
                                   self.locate.attribute(ids[action_id][0], "id"))
                else:
                    ids[action_id] = (a, t.get("name"))
        names = checks.Names(entities, perception_names)
        tasks: list[Task] = []
        seen_tasks: dict[str, Any] = {}  # name -> its first Task element
        started_on: set[str] = set()
        for t in task_elements:
            name = t.get("name")
            if name in seen_tasks:
                self.duplicate("the task", name, self.locate.attribute(t, "name"),
                               self.locate.attribute(seen_tasks[name], "name"))
                continue
            seen_tasks[name] = t
            start_on = self.name_list(t, "startOn", list(perception_names),
                                      codes.UNKNOWN_PERCEPTION, "perception")
            started_on.update(start_on)
            actions = self.actions(t, names, ids)
            tasks.append(Task(name, self.priority(t), actions, self.locate.element(t),
                              start_on))
        for p in perceptions:
            if p.name not in started_on:
                self.sink.note(codes.UNUSED_PERCEPTION,
                               f"no task starts on the perception '{p.name}'", p.span,
                               hint=f'add startOn="{p.name}" to the <Task> that answers it')
        return tuple(perceptions), tuple(tasks), start

    def name_list(self, element: Any, attribute: str, known: list[str], code: Code,
                  what: str) -> tuple[str, ...]:
        value = element.get(attribute)
        if value is None:
            return ()
        result = []
        for token, start, end in numbers(value):
            if token not in known:
                hint = checks.did_you_mean(token, known, what + "s")
                self.sink.error(code, f"{attribute} names an unknown {what} '{token}'",
                                self.locate.attribute(element, attribute, start, end), hint)
            else:
                result.append(token)
        return tuple(result)
