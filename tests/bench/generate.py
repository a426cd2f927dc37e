"""Deterministic inputs for the benchmark (and for tests that need big documents).

Nothing here is random: the same arguments give the same bytes.
"""

from __future__ import annotations

from pathlib import Path

# Call arguments. Every gesture is shorter than the 2.4 s and 2.9 s offsets (hello at
# energy 1 lasts 2.75 s; at its default it would outlast the 2.9 s and be interrupted
# too), and longer than 0.7 s: exactly every third gesture is interrupted.
_GESTURES = ('"beat"', '"show_size"', '"point"', '"shrug"', '"hello", 1.0', '"beat"')
_AGENTS = ("yuki", "ken")
# what the agents say in the speaking variant: a line with every third gesture
_LINES = ("Welcome to our showroom.", "This box is really big, and it weighs almost nothing.",
          "Come closer and try it yourself!", "It folds flat in one move.",
          "We make it from recycled paper.", "Ask me anything you like.",
          "The blue one is my favourite.", "It costs less than you think.")


def _entity(name: str, x: float, model: str = "girl") -> str:
    return f"""    <Entity type="human" name="{name}" resourcePath="{model}">
      <Property name="position">{x:.1f}, 0, 0</Property>
      <Property name="speech_rate">160</Property>
      <StateParameter name="extraversion" type="float" min="0" max="1" default="0.5">
        <BindParameter type="gesture" name="beat" slot="volume" mapping="8, 1"/>
        <BindParameter type="gesture" name="show_size" slot="size" mapping="0.8, 0.1"/>
      </StateParameter>
      <StateParameter name="arousal" type="float" min="0" max="1" default="0.3">
        <BindParameter type="gesture" name="beat" slot="tempo" mapping="1, 0"/>
      </StateParameter>
    </Entity>
"""


def _agent_task(agent: str, minutes: float, speech: bool = False) -> str:
    """A gesture about every 2 s; every third one interrupts the gesture before it
    (it starts 0.7 s after it); a state ramp every 10 s; with `speech`, a line of
    `_LINES` starting with every third gesture (about every 6 s)."""
    count = int(minutes * 60 / 2.0)
    offsets = (2.4, 0.7, 2.9)  # mean 2.0 s; the 0.7 s one lands inside the previous gesture
    lines = [f'    <Task name="talk_{agent}" priority="0">']
    lines.append(f'      <Action id="{agent}_g0">{agent}.gesture("beat")</Action>')
    for i in range(1, count):
        gesture = _GESTURES[i % len(_GESTURES)]
        start = f'{agent}_g{i - 1}:start+{offsets[i % 3]}'
        lines.append(f'      <Action id="{agent}_g{i}" start="{start}">'
                     f'{agent}.gesture({gesture})</Action>')
        if speech and i % 3 == 1:
            lines.append(f'      <Action start="{agent}_g{i}:start">'
                         f'{agent}.speak("{_LINES[(i // 3) % len(_LINES)]}")</Action>')
        if i % 5 == 0:
            value = 0.2 + 0.6 * ((i // 5) % 2)
            parameter = "extraversion" if i % 10 == 0 else "arousal"
            lines.append(f'      <Action start="{agent}_g{i}:start">'
                         f'{agent}.setStateParameter("{parameter}", {value:.1f}, 3.0)</Action>')
    lines.append("    </Task>")
    return "\n".join(lines) + "\n"


def long_presentation(minutes: float, model: str = "girl", speech: bool = False,
                      agents: int = 2) -> str:
    """Two agents (or the first `agents` of them) on the bundled character (or on
    `model`, which the bundled library is then retargeted onto), side by side, for
    `minutes` minutes (saying a line every 6 s or so with `speech`)."""
    names = _AGENTS[:agents]
    entities = "".join(_entity(a, 0.8 * i - 0.4, model) for i, a in enumerate(names))
    tasks = "".join(_agent_task(a, minutes, speech) for a in names)
    start = " ".join(f"talk_{a}" for a in names)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="Benchmark">
{entities}    </Scene>
  </Head>
  <Body startImmediately="{start}">
{tasks}  </Body>
</MPML3D>
"""


# The outside events of `event_presentation`: (perception, first firing, period), so
# that they land at all sorts of moments of the gestures (never in step with them).
_VISITS = (("visitor", 17.3, 37.0), ("question", 29.9, 53.0))


def _reaction_tasks() -> str:
    """Higher-priority tasks that outside events start: each suspends an agent's talk
    (its gesture goes to rest by a transition), plays a gesture of its own and a short
    wait, and the talk resumes with its next action."""
    return """    <Perception name="visitor"/>
    <Perception name="question"/>
    <Task name="greet_visitor" priority="5" startOn="visitor">
      <Action>yuki.gesture("hello", 1.0)</Action>
      <Action>yuki.wait(0.4)</Action>
    </Task>
    <Task name="answer_question" priority="5" startOn="question">
      <Action>ken.gesture("point")</Action>
      <Action>ken.wait(0.3)</Action>
      <Action>ken.signal("visitor")</Action>
    </Task>
"""


def outside_events(minutes: float) -> str:
    """The `--events` file of `event_presentation(minutes)`: NAME@SECONDS a line."""
    end = minutes * 60.0 - 5.0
    lines = []
    for name, first, period in _VISITS:
        t = first
        while t < end:
            lines.append((t, name))
            t += period
    return "".join(f"{name}@{t:.1f}\n" for t, name in sorted(lines))


def event_presentation(minutes: float, model: str = "girl") -> str:
    """`long_presentation` (interruptions every third gesture, state ramps every 10 s)
    with outside events: perceptions fired from outside (`outside_events`) start
    higher-priority tasks that suspend and resume the agents' talk, and one of them
    signals another perception. Bake it with `--events FILE`."""
    text = long_presentation(minutes, model)
    return text.replace("  </Body>", _reaction_tasks() + "  </Body>")


def big_document(target_bytes: int) -> str:
    """A valid document of about `target_bytes`: many tasks of speech and gestures."""
    head = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="Big">
""" + _entity("yuki", 0.0) + """    </Scene>
  </Head>
  <Body startImmediately="t0">
"""
    parts = [head]
    size = len(head)
    task = 0
    while size < target_bytes:
        block = (f'    <Task name="t{task}" priority="{task % 3}">\n'
                 f'      <Action id="s{task}">yuki.speak("This is sentence number {task}, '
                 'and it is really rather long.")</Action>\n'
                 f'      <Action start="s{task}:w4" align="stroke">'
                 'yuki.gesture("show_size", 0.7)</Action>\n'
                 '      <Action>yuki.gesture("beat", volume=6, tempo=0.4)</Action>\n'
                 '      <Action>yuki.setStateParameter("arousal", 0.8, 1.0)</Action>\n'
                 '    </Task>\n')
        parts.append(block)
        size += len(block)
        task += 1
    parts.append("  </Body>\n</MPML3D>\n")
    return "".join(parts)


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def lint_library(folder: Path, motions: int = 20, samples_per_motion: int = 10) -> Path:
    """A lint-clean motion library of ``motions * samples_per_motion`` samples (200 by
    default), each with its own BVH footage, written into ``folder``; returns the XML.

    The footage comes from tests/library/footage_gen.py (the committed test footage's
    generator): the same skeleton and eased wave, at a different size per sample.
    """
    import sys

    root = Path(__file__).resolve().parents[2]
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    from tests.library.footage_gen import bvh_text, wave

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "skel.bvh").write_text(bvh_text(lambda t: {}, 0.0), encoding="utf-8")
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<MotionLibrary version="1.0" skeleton="skel.bvh" transitionRate="0.5">']
    bounds = "".join(f'<Boundary time="{b}"/>' for b in (0, 0.5, 0.8, 1.2, 2.0))
    for m in range(motions):
        lines += [f'  <Motion name="wave{m}" kind="gesture">',
                  '    <Adverb name="size" min="0" max="1" default="0.5"/>',
                  '    <Phase name="prepare"/>', '    <Phase name="stroke" vital="true"/>',
                  '    <Phase name="hold" vital="true" hold="true"/>',
                  '    <Phase name="return"/>']
        for k in range(samples_per_motion):
            size = k / (samples_per_motion - 1)  # evenly spread, ends included: no LP022
            name = f"wave{m}_{k}.bvh"
            amp = 0.4 + 0.6 * size + 0.01 * m
            (folder / name).write_text(bvh_text(wave(amp), 2.0), encoding="utf-8")
            lines.append(f'    <Sample name="s{k}" footage="{name}" position="{size:.6g}">'
                         f'{bounds}</Sample>')
        lines.append("  </Motion>")
    lines.append("</MotionLibrary>")
    path = folder / "library.xml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


_SMALL_GESTURES = ("hello", "beat", "show_size", "point", "fold_arms", "shrug")


def small_document(index: int) -> str:
    """A small presentation (one agent, two gestures and a sentence, a few seconds), the
    index choosing the gestures and words: for batch bakes of many documents."""
    first = _SMALL_GESTURES[index % 6]
    second = _SMALL_GESTURES[(index // 6) % 6]
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="small_{index}">
      <Entity type="human" name="yuki" resourcePath="girl"/>
    </Scene>
  </Head>
  <Body startImmediately="talk">
    <Task name="talk" priority="0">
      <Action>yuki.gesture("{first}")</Action>
      <Action>yuki.speak("This is document number {index}.")</Action>
      <Action>yuki.gesture("{second}")</Action>
    </Task>
  </Body>
</MPML3D>
"""


def write_small_documents(folder: Path, count: int) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(count):
        path = folder / f"small_{i:03d}.mpml"
        path.write_text(small_document(i), encoding="utf-8")
        paths.append(path)
    return paths
