"""The schema check: schema/mpml3d.xsd, in words a person understands (X110).

The shipped XSD is XSD 1.1 (one assertion: min <= default <= max). Building it with
xmlschema costs about half a second, too slow for `mpmlc validate` (cli.md: well under
0.4 s), so the run-time check compiles a 1.0 copy with the assertions stripped using
libxml2 (lxml.etree.XMLSchema, a few milliseconds) and the semantic pass checks the
assertion itself (X112). tests/front/test_schema.py keeps the XSD honest with xmlschema's
XSD 1.1 on the samples and the broken corpus.
"""

from __future__ import annotations

import functools
import re
from typing import Any

from lxml import etree

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.front.source import Source, Tag

_XS = "{http://www.w3.org/2001/XMLSchema}"

# what the schema's simple types mean, for the messages
_TYPE_WORDS = {
    "Identifier": "an identifier (a letter or _, then letters, digits or _)",
    "Name": "a name without spaces or commas",
    "ActionId": "a name without spaces, commas or colons",
    "NameList": "one or more names separated by spaces or commas",
    "Number": "a finite number such as 0.5 or -2",
    "StateType": "one of float, int, bool",
    "NonEmptyText": "some text",
    "xs:integer": "a whole number such as 0 or 5",
    "xs:double": "a number",
    "xs:string": "text",
}

_CHILDREN = {
    "MPML3D": "<Head> then <Body>",
    "Head": "one <Scene> or <Entities>",
    "Scene": "one or more <Entity>",
    "Entities": "one or more <Entity>",
    "Entity": "<Resource>, <Property> and <StateParameter> elements",
    "StateParameter": "<BindParameter> elements",
    "Body": "<Perception> and <Task> elements",
    "Task": "<Action> elements",
}


@functools.lru_cache(maxsize=1)
def _schema() -> etree.XMLSchema:
    from mpmlc.paths import schema_path

    tree = etree.parse(str(schema_path("mpml3d")),
                       etree.XMLParser(resolve_entities=False, no_network=True))
    for node in list(tree.iter(_XS + "assert", _XS + "assertion")):
        node.getparent().remove(node)
    return etree.XMLSchema(tree)


_ELEMENT = re.compile(r"^Element '([^']+)'(?:, attribute '([^']+)')?: (.*)$", re.S)
_EXPECTED = re.compile(r"Expected is(?: one of)? \( ([^)]*) \)")
_NOT_VALID = re.compile(r"'(.*)' is not a valid value of the (?:local )?(?:atomic|union|list)"
                        r" type(?: '([^']+)')?", re.S)
_FACET = re.compile(r"\[facet '(\w+)'\] The value '(.*?)' (?:is not|has)", re.S)
_ENUM = re.compile(r"set \{(.*)\}")


def _expected(message: str) -> str:
    m = _EXPECTED.search(message)
    if not m:
        return ""
    names = [f"<{n.strip()}>" for n in m.group(1).split(",") if n.strip()]
    if len(names) == 1:
        return names[0]
    return ", ".join(names[:-1]) + " or " + names[-1]


def _explain(element: str, attribute: str | None, message: str,
             messages: list[str]) -> tuple[str, str | None]:
    """(message, hint) for one libxml2 schema error; never the raw text when known."""
    parent_words = _CHILDREN.get(element)
    if attribute:
        if "is not allowed" in message:
            return (f"<{element}> has no attribute '{attribute}'",
                    "see docs/language.md for the attributes of each element")
        if "is required but missing" in message:
            return f"<{element}> needs the attribute '{attribute}'", None
        value = None
        words = None
        for text in messages:
            f = _FACET.search(text)
            if f and value is None:
                value = f.group(2)
                if f.group(1) == "enumeration":
                    e = _ENUM.search(text)
                    if e:
                        words = "one of " + ", ".join(
                            x.strip().strip("'") for x in e.group(1).split(","))
            n = _NOT_VALID.search(text)
            if n:
                value = value if value is not None else n.group(1)
                if words is None and n.group(2):
                    words = _TYPE_WORDS.get(n.group(2))
        if value is not None:
            return (f"'{value}' is not a valid value for {attribute} of <{element}>"
                    + (f": it must be {words}" if words else ""), None)
    m = re.search(r"The attribute '([^']+)' is required but missing", message)
    if m:
        return f"<{element}> needs the attribute '{m.group(1)}'", None
    if "This element is not expected" in message:
        expected = _expected(message)
        return (f"<{element}> is not allowed here" + (f"; expected {expected}" if expected
                                                      else ""),
                "check the spelling and the nesting (docs/language.md, section 1)")
    if "Missing child element" in message:
        expected = _expected(message)
        return (f"<{element}> is missing {expected or 'a child element'}",
                f"<{element}> holds {parent_words}" if parent_words else None)
    if "No matching global declaration" in message:
        return (f"the root element is <{element}>; an MPML3D document starts with "
                "<MPML3D version=\"1.0\">", None)
    if "Character content" in message or "content other than whitespace" in message:
        return (f"<{element}> cannot hold text" + (f", only {parent_words}" if parent_words
                                                     else ""),
                "move the text into an <Action> or <Property>")
    if "Element content is not allowed" in message or "simple type" in message:
        return f"<{element}> holds text only, not elements", None
    for text in messages:
        n = _NOT_VALID.search(text)
        if n:
            words = _TYPE_WORDS.get(n.group(2) or "")
            return (f"'{n.group(1).strip()}' is not valid content for <{element}>"
                    + (f": it must be {words}" if words else ""), None)
    clean = re.sub(r"\s+", " ", message).strip().rstrip(".")
    return f"<{element}> is not valid here: {clean}", None


def check_schema(root: Any, source: Source, elements: dict[int, Tag], sink: Sink) -> bool:
    """Validate; each problem becomes one X110 at its element (attribute value when it is
    about an attribute). Returns True when the document is valid."""
    schema = _schema()
    if schema.validate(root):
        return True
    by_line: dict[int, list[Any]] = {}
    for element in root.iter():
        if isinstance(element.tag, str) and element.sourceline:
            by_line.setdefault(element.sourceline, []).append(element)
    groups: dict[tuple[int, str, str | None], list[str]] = {}
    for error in schema.error_log:
        m = _ELEMENT.match(error.message)
        if m:
            key = (error.line, m.group(1), m.group(2))
            groups.setdefault(key, []).append(m.group(3))
        else:
            groups.setdefault((error.line, "", None), []).append(error.message)
    for (line, element, attribute), messages in groups.items():
        message, hint = _explain(element or "MPML3D", attribute, messages[0], messages)
        at_name = any("is not allowed" in m for m in messages)
        span = _span(source, elements, by_line.get(line, []), element, attribute, line,
                     at_name)
        if any("Character content" in m for m in messages):
            span = _text_span(source, elements, root, span) or span
        sink.error(codes.SCHEMA, message, span, hint)
    return False


def _span(source: Source, elements: dict[int, Tag], candidates: list[Any], name: str,
          attribute: str | None, line: int, at_name: bool = False) -> Span:
    for element in candidates:
        if element.tag != name:
            continue
        tag = elements.get(id(element))
        if tag is None:
            break
        if attribute and at_name:
            where = tag.name_start(attribute)
            if where is not None:
                return source.span(where, where + len(attribute))
        if attribute and attribute in tag.attributes:
            start, end = tag.attributes[attribute]
            if end > start:
                return source.span(start, end)
            return source.span(start - 1, start + 1)
        return source.span(tag.start + 1, tag.start + 1 + len(tag.name))
    text = source.line_text(line)
    column = text.find("<" + name) + 1 if name else 0
    if column > 0:
        return Span.at(source.file, line, column + 1, len(name))
    return Span.at(source.file, max(line, 1), 1, max(len(text.strip()), 1))


def _text_span(source: Source, elements: dict[int, Tag], root: Any, near: Span) -> Span | None:
    """The first stray text inside the element that `near` points at (an element-only
    element holding text): its first line, from its first visible character."""
    for element in root.iter():
        tag = elements.get(id(element))
        if tag is None or not isinstance(element.tag, str):
            continue
        if source.span(tag.start + 1).line != near.line or element.tag != source.text[
                tag.start + 1:tag.start + 1 + len(element.tag)]:
            continue
        pieces = [element.text] + [child.tail for child in element]
        if not any(p and p.strip() for p in pieces):
            return None
        text = source.text
        i = tag.end
        while i < len(text):
            if text.startswith("<!--", i):
                close = text.find("-->", i)
                i = len(text) if close < 0 else close + 3
            elif text[i] == "<":
                close = text.find(">", i)
                if text.startswith("</", i) and text.startswith(element.tag, i + 2):
                    return None
                i = len(text) if close < 0 else close + 1
            elif not text[i].isspace():
                end = i
                while end < len(text) and text[end] not in "<\n":
                    end += 1
                stripped = text[i:end].rstrip()
                return source.span(i, i + max(len(stripped), 1))
            else:
                i += 1
        return None
    return None
