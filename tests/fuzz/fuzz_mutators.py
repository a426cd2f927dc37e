"""The campaign's mutation kinds, each a pure function of (seed bytes, random.Random).

byte      bit flips, deletions, insertions of XML, numeric and typographic snippets,
          truncation, duplication, line-end changes (CR, CR LF, U+2028)
xml       XML-aware: delete, duplicate or move elements, odd attribute values and texts
action    an Action's call text rewritten from a small grammar of calls and odd arguments
timeline  tasks, priorities, perceptions, signals, start references and waits rewired
library   a motion library's numbers, names and structure (and skeleton/footage paths)
bvh       BVH-aware: braces, End Sites, channel counts, frame counts, odd numbers
gltf      glTF-aware: a JSON value anywhere in a GLB replaced by an odd one (huge counts,
          booleans, cycles among nodes), or the binary chunk's bytes flipped

Every mutator is deterministic for a given Random; the campaign seeds one per mutant.
"""

from __future__ import annotations

import copy
import json
import random
import re
from collections.abc import Callable
from typing import Any

from lxml import etree

TYPOGRAPHIC = ["\u201c", "\u201d", "\u2018", "\u2019", "\u2013", "\u2014", "\u00a0", "\u200b",
               "\u2026", "\ufeff", "\u2028", "\u2029", "\u0085"]
ODD_NUMBERS = ["nan", "NaN", "inf", "-INF", "-1", "0", "-0", "1e308", "-1e308", "1.8e308",
               "1e309", "1e-320", "1e", "1E+", "1e-", "1.e", ".e1", "9" * 40, "9" * 5000,
               "0x10", "1,2", "1e300", "1e38", "1e-6", "2147483648", "18446744073709551616",
               "3590", "86400", "86401", "0.0001"]
SNIPPETS = [b"\x00", b"\xff", b"\xc3", b"\xed\xa0\x80", b"&", b"&amp;", b"&#0;", b"&#x1F600;",
            b"<", b">", b"</", b"/>", b'"', b"'", b"]]>", b"<!--", b"<![CDATA[", b"<?x?>",
            b"<!DOCTYPE x>", b"\r", b"\r\n", b"\n", b"\t", b"\x0b", b"\x0c", b" ", b",", b":",
            b"{", b"}", *[n.encode() for n in ODD_NUMBERS[:20]],
            *[t.encode() for t in TYPOGRAPHIC]]
ODD_VALUES = ["", " ", *ODD_NUMBERS, "s1:w0", "s1:w999", "s1:start+1", "s1:end-0.5", "intro",
              "beat", "yuki", "girl", "../../x", "/etc/passwd", "\u00fc", "\u201cx\u201d",
              "true", "stroke", "x" * 300, "p0", "main", "later", "poke", "agent_pwd"]
ATTRIBUTES = ["name", "type", "priority", "start", "startOn", "startImmediately", "id", "align",
              "min", "max", "default", "mapping", "slot", "resourcePath", "version",
              "footage", "skeleton", "position", "animation", "time", "kind", "loop", "vital",
              "hold", "transitionRate", "skeletonScale", "scale"]

Mutator = Callable[[bytes, random.Random], bytes]


def byte_mutation(seed: bytes, rng: random.Random) -> bytes:
    data = bytearray(seed)
    for _ in range(rng.randint(1, 4)):
        op = rng.choice(["flip", "delete", "insert", "insert", "truncate", "duplicate",
                         "typography", "line_ends"])
        size = len(data)
        at = rng.randrange(max(size, 1))
        if op == "flip" and size:
            data[at] ^= 1 << rng.randrange(8)
        elif op == "delete" and size:
            del data[at:at + rng.randint(1, 64)]
        elif op == "insert":
            data[at:at] = rng.choice(SNIPPETS) if rng.random() < 0.8 else rng.randbytes(
                rng.randint(1, 8))
        elif op == "truncate":
            del data[at:]
        elif op == "duplicate" and size:
            data[at:at] = data[at:at + rng.randint(1, 200)]
        elif op == "typography":
            spots = [i for i in range(len(data)) if data[i] in b"\"'-"]
            if spots:
                i = rng.choice(spots)
                data[i:i + 1] = rng.choice(TYPOGRAPHIC).encode()
        elif op == "line_ends":
            end = rng.choice([b"\r", b"\r\n", "\u2028".encode(), b"\n\n"])
            data = bytearray(bytes(data).replace(b"\n", end))
    return bytes(data)


def _tree(seed: bytes) -> Any:
    return etree.fromstring(seed, etree.XMLParser(resolve_entities=False, no_network=True,
                                                  remove_comments=False))


def _serialise(root: Any) -> bytes:
    return bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8"))


def xml_mutation(seed: bytes, rng: random.Random) -> bytes:
    root = _tree(seed)
    for _ in range(rng.randint(1, 4)):
        elements = [e for e in root.iter() if isinstance(e.tag, str)]
        target = rng.choice(elements)
        parent = target.getparent()
        op = rng.choice(["delete", "duplicate", "move", "attribute", "attribute",
                         "drop_attribute", "text"])
        if op == "delete" and parent is not None:
            parent.remove(target)
        elif op == "duplicate" and parent is not None:
            parent.insert(parent.index(target), copy.deepcopy(target))
        elif op == "move" and parent is not None and len(parent) > 1:
            parent.remove(target)
            parent.insert(rng.randint(0, len(parent)), target)
        elif op == "attribute":
            name = rng.choice(sorted(target.attrib) + ATTRIBUTES)
            target.set(name, rng.choice(ODD_VALUES))
        elif op == "drop_attribute" and target.attrib:
            del target.attrib[rng.choice(sorted(target.attrib))]
        elif op == "text":
            target.text = rng.choice(ODD_VALUES)
    return _serialise(root)


VERBS = ["gesture", "speak", "write", "setStateParameter", "wait", "signal", "frobnicate"]
STRINGS = ['"beat"', '"point"', '"hello"', '"wave"', '"nod"', '"arousal"', '"poke"',
           '"hunter2"', '"my password is hunter2"', '"\u201cx\u201d"', '""', "'single'",
           '"a\\"b"', '"' + "w " * 400 + '"', '"\u00fc\u00df\u4e16"']
KEYWORDS = ["tempo", "volume", "size", "seconds", "align", "x"]


def _argument(rng: random.Random) -> str:
    kind = rng.random()
    if kind < 0.35:
        return rng.choice(STRINGS)
    if kind < 0.75:
        return rng.choice([*ODD_NUMBERS[:30], "0.5", "1", "2", "0.2"])
    if kind < 0.85:
        return rng.choice(["true", "false", "True", "none", "(", ")", ",", "=", "x"])
    return f"{rng.choice(KEYWORDS)}={rng.choice([*ODD_NUMBERS[:20], '0.5'])}"


def call_text(rng: random.Random, receivers: list[str]) -> str:
    receiver = rng.choice([*receivers, "nobody", "", "yuki.yuki"])
    verb = rng.choice(VERBS)
    arguments = ", ".join(_argument(rng) for _ in range(rng.choice([0, 1, 1, 2, 2, 3, 4])))
    text = f"{receiver}.{verb}({arguments})"
    if rng.random() < 0.1:
        text = text[:rng.randrange(len(text) + 1)]
    return text


def action_mutation(seed: bytes, rng: random.Random) -> bytes:
    root = _tree(seed)
    actions = list(root.iter("Action"))
    receivers = sorted({e.get("name", "") for e in root.iter("Entity")} - {""}) or ["yuki"]
    for _ in range(rng.randint(1, 3)):
        if not actions:
            break
        target = rng.choice(actions)
        target.text = call_text(rng, receivers)
        if rng.random() < 0.3:
            target.set(rng.choice(["start", "align", "id"]), rng.choice(ODD_VALUES))
    return _serialise(root)


def timeline_mutation(seed: bytes, rng: random.Random) -> bytes:
    """Rewire tasks: perceptions, signals between tasks, priorities, start references."""
    root = _tree(seed)
    body = next(root.iter("Body"), None)
    if body is None:
        return _serialise(root)
    receivers = sorted({e.get("name", "") for e in root.iter("Entity")} - {""}) or ["yuki"]
    who = receivers[0]
    perceptions = [p.get("name") for p in body.iter("Perception")]
    for _ in range(rng.randint(1, 4)):
        tasks = list(body.iter("Task"))
        op = rng.choice(["new_task", "signal", "priority", "start_ref", "wait", "storm",
                         "start_immediately"])
        if op == "new_task" or not tasks:
            name = f"t{rng.randrange(100)}"
            perception = f"p{rng.randrange(5)}"
            if perception not in perceptions:
                etree.SubElement(body, "Perception", name=perception)
                perceptions.append(perception)
            task = etree.SubElement(body, "Task", name=name, priority=str(rng.randint(-3, 9)),
                                    startOn=perception)
            for _ in range(rng.randint(1, 4)):
                action = etree.SubElement(task, "Action")
                action.text = rng.choice([f'{who}.signal("{rng.choice(perceptions)}")',
                                          f"{who}.wait({rng.choice(['0', '0.001', '1', '5'])})",
                                          f'{who}.gesture("beat")', f'{who}.speak("hi there")'])
        elif op == "signal":
            action = etree.SubElement(rng.choice(tasks), "Action")
            action.text = f'{who}.signal("{rng.choice(perceptions or ["poke"])}")'
        elif op == "priority":
            rng.choice(tasks).set("priority", rng.choice(["-1", "0", "5", "1e9", "1000000001",
                                                          "x", "9" * 30]))
        elif op == "start_ref":
            actions = list(rng.choice(tasks).iter("Action"))
            if len(actions) > 1:
                first, later = actions[0], rng.choice(actions[1:])
                first.set("id", first.get("id") or "a0")
                later.set("start", rng.choice([f"{first.get('id')}:end",
                                               f"{first.get('id')}:start+0.5",
                                               f"{first.get('id')}:w1",
                                               f"{first.get('id')}:w99", "zz:end"]))
                if rng.random() < 0.3:  # a cycle
                    later.set("id", later.get("id") or "a1")
                    first.set("start", f"{later.get('id')}:end")
        elif op == "wait":
            action = etree.SubElement(rng.choice(tasks), "Action")
            action.text = f"{who}.wait({rng.choice(['3590', '86400', '0.001', '1e-9', '600'])})"
        elif op == "storm":
            for i in range(rng.randint(2, 8)):
                name = f"s{i}"
                if name not in perceptions:
                    etree.SubElement(body, "Perception", name=name)
                    perceptions.append(name)
                task = etree.SubElement(body, "Task", name=f"storm{i}", priority=str(i),
                                        startOn=name)
                for k in range(rng.randint(1, 3)):
                    action = etree.SubElement(task, "Action")
                    action.text = f'{who}.signal("s{(i + k + 1) % 8}")'
                action = etree.SubElement(task, "Action")
                action.text = f"{who}.wait({rng.choice(['0.001', '1', '20'])})"
            action = etree.SubElement(tasks[0], "Action")
            action.text = f'{who}.signal("s0")'
        elif op == "start_immediately":
            body.set("startImmediately", " ".join(rng.sample(
                [t.get("name", "") for t in tasks], k=min(len(tasks), rng.randint(1, 3)))))
    return _serialise(root)


LIBRARY_VALUES = {"time": ["0", "0.5", "-1", "1e", "1E+", "1e-", "1.e", "1e308", "nan", "2.5"],
                  "transitionRate": ["0", "1e", "1e-9", "1e308", "-1", "0.5"],
                  "skeletonScale": ["1e-6", "1e", "1e37", "1e300", "0", "-0.01", "100"],
                  "scale": ["1e300", "1e308", "1e38", "1e-6", "1e", "1.e", "0", "-1"],
                  "position": ["", "0.5", "0.5, 0.5", "nan", "1e", "2"],
                  "min": ["0", "-1e308", "1e"], "max": ["1", "1e308", "1E+"],
                  "default": ["0.5", "nan", "1e-"],
                  "footage": ["footage/" + "x" * 300 + ".bvh", "../x.bvh", "/etc/passwd",
                              "footage/skel.bvh", "footage/wave.glb", "footage"],
                  "skeleton": ["footage/" + "x" * 300 + ".bvh", "footage/wave_small.bvh",
                               "footage/skel.glb", "nope.bvh"],
                  "kind": ["gesture", "secondary", "x"], "loop": ["true", "false", "2"],
                  "vital": ["true", "1", "x"], "hold": ["true", "false"]}


def library_mutation(seed: bytes, rng: random.Random) -> bytes:
    root = _tree(seed)
    for _ in range(rng.randint(1, 3)):
        elements = [e for e in root.iter() if isinstance(e.tag, str)]
        target = rng.choice(elements)
        names = [n for n in LIBRARY_VALUES if n in target.attrib] or list(LIBRARY_VALUES)
        if rng.random() < 0.8:
            name = rng.choice(names)
            target.set(name, rng.choice(LIBRARY_VALUES[name]))
        elif target.getparent() is not None:
            parent = target.getparent()
            if rng.random() < 0.5:
                parent.remove(target)
            else:
                parent.insert(parent.index(target), copy.deepcopy(target))
    return _serialise(root)


def bvh_mutation(seed: bytes, rng: random.Random) -> bytes:
    text = seed.decode("utf-8", errors="replace")
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        op = rng.choice(["brace", "end_site", "channels", "frames", "number", "delete_line",
                         "duplicate_line", "one_joint", "line_ends"])
        i = rng.randrange(len(lines))
        if op == "brace":
            lines.insert(i, rng.choice(["{", "}", "{ {", "} }"]))
        elif op == "end_site":
            lines.insert(i, rng.choice(["End Site", "End Site\n{\n{", "End Site\n{\nOFFSET 0 0 0",
                                        "JOINT X\n{"]))
        elif op == "channels":
            lines = [re.sub(r"CHANNELS \d+", f"CHANNELS {rng.choice([0, 2, 4, 9, 10, -1])}",
                            line, count=1) if rng.random() < 0.2 else line for line in lines]
        elif op == "frames":
            lines = [re.sub(r"Frames:\s*\d+", f"Frames: {rng.choice(['0', '1', '99999', 'x'])}",
                            line) for line in lines]
        elif op == "number":
            words = lines[i].split(" ")
            j = rng.randrange(len(words))
            words[j] = rng.choice(ODD_NUMBERS)
            lines[i] = " ".join(words)
        elif op == "delete_line" and len(lines) > 1:
            del lines[i]
        elif op == "duplicate_line":
            lines.insert(i, lines[i])
        elif op == "one_joint":
            return (b"HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation "
                    b"Yrotation\n  End Site\n  {\n    OFFSET 0 10 0\n  }\n}\nMOTION\nFrames: 2\n"
                    b"Frame Time: " + rng.choice([b"1", b"0", b"1e-300", b"nan"]) +
                    b"\n0 0 0\n0 0 0\n")
        elif op == "line_ends":
            return rng.choice(["\r", "\r\n"]).join(lines).encode()
    return "\n".join(lines).encode()


def _glb_parts(data: bytes) -> tuple[Any, bytes]:
    length = int.from_bytes(data[12:16], "little")
    return json.loads(data[20:20 + length]), data[20 + length + 8:]


def _glb(doc: Any, binary: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (b"glTF" + (2).to_bytes(4, "little") + total.to_bytes(4, "little")
            + len(text).to_bytes(4, "little") + b"JSON" + text
            + len(binary).to_bytes(4, "little") + b"BIN\0" + binary)


ODD_JSON: list[Any] = [2**31, 2**64, -1, 0, 1, True, False, None, 1.5, "x", [], {}, [0, 0],
                       1e308, [2**31]]


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    found = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            found += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value[:16]):
            found += _paths(v, (*prefix, i))
    return found


def gltf_mutation(seed: bytes, rng: random.Random) -> bytes:
    if seed[:4] != b"glTF":
        return byte_mutation(seed, rng)
    doc, binary = _glb_parts(seed)
    for _ in range(rng.randint(1, 3)):
        op = rng.choice(["value", "value", "value", "cycle", "count", "binary", "drop"])
        nodes = doc.get("nodes") if isinstance(doc, dict) else None
        accessors = doc.get("accessors") if isinstance(doc, dict) else None
        if op == "cycle" and isinstance(nodes, list) and len(nodes) > 1:
            a, b = rng.sample(range(len(nodes)), 2)
            for parent, child in ((a, b), (b, a)):
                if isinstance(nodes[parent], dict):
                    children = nodes[parent].setdefault("children", [])
                    if isinstance(children, list):
                        children.append(child)
        elif op == "count" and isinstance(accessors, list) and accessors:
            target = rng.choice(accessors)
            if isinstance(target, dict):
                target["count"] = rng.choice([2**31, 2**64, True, -1, 10**9])
        elif op == "binary" and binary:
            data = bytearray(binary)
            for _ in range(rng.randint(1, 16)):
                data[rng.randrange(len(data))] = rng.randrange(256)
            binary = bytes(data)
        else:
            paths = _paths(doc)
            if not paths:
                continue
            path = rng.choice(paths)
            parent = doc
            for key in path[:-1]:
                parent = parent[key]
            if op == "drop" and isinstance(parent, dict):
                del parent[path[-1]]
            else:
                parent[path[-1]] = copy.deepcopy(rng.choice(ODD_JSON))
    return _glb(doc, binary)


MUTATORS: dict[str, Mutator] = {"byte": byte_mutation, "xml": xml_mutation,
                                "action": action_mutation, "timeline": timeline_mutation,
                                "library": library_mutation, "bvh": bvh_mutation,
                                "gltf": gltf_mutation}
