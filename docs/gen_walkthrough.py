"""Write docs/architecture.md: the stages, the packages and their modules (read from the
code), the layering rules, and one document walked through every stage with the real
intermediate values, computed here by calling the stages one by one.

    .venv/bin/python docs/gen_walkthrough.py

Run it again when the code changes; the prose lives in this file.
"""

from __future__ import annotations

import ast
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "docs" / "architecture.md"
SAMPLE = ROOT / "docs" / "tutorial" / "01_hello.mpml"
PACKAGES = ("diagnostics", "front", "library", "speech", "timeline", "motion", "bake", "vrm",
            "inspect", "preview")
FRAME_TIME = 1.0  # seconds: the frame whose pose is shown


def first_line(path: Path) -> str:
    """The first sentence-line of a module's docstring."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    text = " ".join(doc.split("\n\n")[0].split())
    return text.replace("|", "\\|")


def module_table() -> str:
    out = []
    top = sorted(p for p in (ROOT / "mpmlc").glob("*.py"))
    out.append("### `mpmlc/` (top level)\n")
    out.append("| module | lines | what it says it does |\n|---|---:|---|")
    for path in top:
        lines = len(path.read_text(encoding="utf-8").splitlines())
        out.append(f"| `{path.name}` | {lines} | {first_line(path)} |")
    out.append("")
    for package in PACKAGES:
        out.append(f"### `mpmlc/{package}/`\n")
        out.append("| module | lines | what it says it does |\n|---|---:|---|")
        for path in sorted((ROOT / "mpmlc" / package).glob("*.py")):
            lines = len(path.read_text(encoding="utf-8").splitlines())
            out.append(f"| `{path.name}` | {lines} | {first_line(path)} |")
        out.append("")
    return "\n".join(out)


def fmt(values: np.ndarray | tuple[float, ...], digits: int = 4) -> str:
    return "[" + ", ".join(f"{float(v):.{digits}f}" for v in values) + "]"


def walkthrough() -> str:
    """Call the stages one after another on SAMPLE and describe what each returns."""
    from mpmlc import __version__
    from mpmlc.bake.evaluate import evaluate_timeline, frame_times
    from mpmlc.bake.gltf_pack import pack, to_glb
    from mpmlc.bake.gltf_writer import build_scene
    from mpmlc.diagnostics import Sink
    from mpmlc.front import load_document
    from mpmlc.library import load_library
    from mpmlc.timeline import build_timeline
    from mpmlc.timeline.options import TimelineOptions

    rel = SAMPLE.relative_to(ROOT).as_posix()
    out: list[str] = []
    sink = Sink()

    # 1. front
    document = load_document(SAMPLE, sink)
    assert document is not None and not sink.has_errors, sink.diagnostics
    entity = document.entities[0]
    task = document.tasks[0]
    out.append(f"The document is the tutorial's first step, [`{rel}`](tutorial/01_hello.mpml):\n")
    out.append("```xml\n" + SAMPLE.read_text(encoding="utf-8") + "```\n")
    out.append("### 1. front: text to `Document`\n")
    out.append("`mpmlc.front.load_document(path, sink)` reads the bytes safely (`xmlsafe`), "
               "parses them with lxml, checks them against `schema/mpml3d.xsd`, builds the "
               "frozen model (`build`), parses each action's call text (`calls`), checks "
               "names, calls and bindings (`checks`, which binds each call once into its "
               "typed action node, `nodes`) and resolves resources (`resolve`). "
               f"It returns a `Document` and puts {len(sink.diagnostics)} diagnostics in "
               "the sink. A few of its fields:\n")
    library_path = entity.library_path
    assert library_path is not None
    shown_library = "mpmlc/" + library_path.resolve().relative_to(
        (ROOT / "mpmlc").resolve()).as_posix() if (ROOT / "mpmlc").resolve() in \
        library_path.resolve().parents else library_path.name
    out.append("```text")
    out.append(f"Document.version           = {document.version!r}")
    out.append(f"Document.scene_name        = {document.scene_name!r}")
    out.append(f"Document.start_immediately = {document.start_immediately!r}")
    out.append(f"Entity.name, .type         = {entity.name!r}, {entity.type!r}")
    out.append(f"Entity.resource_path       = {entity.resource_path!r}")
    out.append(f"Entity.library_path        = {shown_library}  (resolved from resourcePath)")
    out.append(f"Entity.speech_rate         = {entity.speech_rate} words per minute (default)")
    out.append(f"Task.name, .priority       = {task.name!r}, {task.priority}")
    for action in task.actions:
        call = action.call
        assert call is not None
        args = ", ".join(repr(a.value) for a in call.args)
        out.append(f"Action (line {action.span.line}, col {call.span.column})"
                   f" = Call(receiver={call.receiver!r}, verb={call.verb!r}, args=({args},))")
        node = action.node
        assert node is not None
        fields = ", ".join(f"{k}={v!r}" for k, v in node.__dict__.items())
        out.append(f"  .node = {type(node).__name__}({fields})")
    out.append("```\n")

    # 2. library
    library = load_library(library_path, sink)
    assert library is not None
    skeleton = library.skeleton
    out.append("### 2. library: `library.xml` and footage to `Library`\n")
    out.append("`mpmlc.library.load_library(path, sink)` reads the library declaration "
               "(`reader`, `decl`), the skeleton and skinned mesh (`skeleton`, from "
               "`girl.glb`), and every sample's footage (`gltf_footage`, `bvh`) into "
               "arrays, then runs the lint rules that would make them meaningless.\n")
    out.append("```text")
    out.append(f"Skeleton: {len(skeleton.names)} joints, root {skeleton.names[skeleton.root]!r}, "
               f"first ones {list(skeleton.names[:6])}")
    mesh = skeleton.mesh
    if mesh is not None:
        out.append(f"SkinnedMesh: {mesh.positions.shape[0]} vertices, "
                   f"{mesh.indices.shape[0] // 3} triangles")
    out.append(f"transitionRate: {library.transition_rate}")
    for name, motion in library.motions.items():
        phases = [p.name for p in motion.decl.phases]
        out.append(f"motion {name!r:12} {motion.decl.kind:9} phases {phases}, "
                   f"{len(motion.tracks)} sample(s)")
    hello = library.motions["hello"]
    out.append(f"hello: boundaries (K, n+1) = {hello.boundaries.tolist()} s, "
               f"sample positions (K, D) = {hello.positions.tolist()}")
    track0 = hello.tracks[0]
    out.append(f"hello sample 0: times {track0.times.shape} {track0.times.dtype}, rotations "
               f"{track0.rotations.shape} {track0.rotations.dtype} (xyzw)")
    out.append("```\n")

    # 3. timeline
    timeline = build_timeline(document, {library_path: library}, TimelineOptions(), sink)
    assert timeline is not None
    track = timeline.tracks[0]
    out.append("### 3. timeline: `Document` + `Library` to `Timeline`\n")
    out.append("`mpmlc.timeline.build_timeline(document, libraries, options, sink)` runs the "
               "reactive schedule (`scheduler`: the event loop, tasks, priorities, "
               "perceptions; `runs`, `sync`: actions and their start references; `verbs`: "
               "what each action node does; `align`, `passes`: aligned gestures; `clock`: "
               "a gesture's normalised time; `mpmlc.speech`: voices, word times and audio "
               "from eSpeak NG; `state`: ramps and "
               "bindings; `body`: what each body does, as segments). Its output describes "
               "what happens when, not poses.\n")
    out.append("```text")
    out.append(f"Timeline.duration = {timeline.duration:.4f} s, {len(timeline.events)} trace "
               f"events, {len(timeline.captions)} caption(s)")
    out.append(f"EntityTrack {track.entity.name!r}: {len(track.segments)} segments")
    for segment in track.segments:
        out.append(f"  {segment.kind:10} {segment.start:7.3f} .. {segment.end:7.3f} s"
                   f"  ({type(segment).__name__})")
    out.append("events:")
    for event in timeline.events:
        detail = ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in event.detail.items() if k != "text")
        out.append(f"  {event.time:7.3f}  {event.event:10} {event.action or event.task or '':26}"
                   f" {detail}")
    for caption in timeline.captions:
        out.append(f"caption {caption.start:.3f} .. {caption.end:.3f} {caption.entity}: "
                   f"{caption.text!r}")
    out.append("```\n")

    # 4. motion, through bake's evaluation
    fps = 30.0
    baked = evaluate_timeline(timeline, fps, True)
    bt = baked[0]
    times = frame_times(timeline.duration, fps)
    frame = int(np.argmin(np.abs(times - FRAME_TIME)))
    moving = np.argmax(np.abs(np.diff(bt.rotations, axis=0)).sum(axis=(0, 2)))
    joint = skeleton.names[moving]
    q = bt.rotations[frame, moving]
    rest = skeleton.rest_rotations[moving]
    angle = float(np.degrees(2 * np.arccos(min(1.0, abs(float(np.dot(q, rest)))))))
    out.append("### 4. motion (called by bake): `Timeline` to poses\n")
    out.append("`mpmlc.bake.evaluate.evaluate_timeline(timeline, fps)` evaluates each "
               "segment once over all the frames inside it with the numpy-only `motion` "
               "package (`shepard` weights over the sample positions, `timewarp` phase "
               "normalisation, `blend`, `transition`, `secondary` layers, `quat`).\n")
    out.append("```text")
    out.append(f"frame times: {times.shape[0]} frames at {fps:g} fps, {times[0]:.3f} .. "
               f"{times[-1]:.4f} s (the exact end included)")
    out.append(f"BakedTrack.rotations {bt.rotations.shape} {bt.rotations.dtype} xyzw, "
               f"root_translation {bt.root_translation.shape}")
    out.append(f"most-moving joint: {joint!r} (index {moving})")
    out.append(f"  at frame {frame} (t = {times[frame]:.4f} s, in the hello's 'wave' phase): "
               f"q = {fmt(q)}")
    out.append(f"  its rest rotation:                           q = {fmt(rest)}")
    out.append(f"  {angle:.1f} degrees away from rest, |q| = {np.linalg.norm(q):.6f}")
    out.append("```\n")

    # 5. glTF
    scene = build_scene(timeline, baked, fps, 0.0, __version__)
    gltf, blob = pack(scene)
    data = to_glb(gltf, blob)
    animation = gltf.animations[0]
    out.append("### 5. bake: poses to glTF\n")
    out.append("`gltf_writer.build_scene` builds the glTF objects by reference, one builder "
               "per concept; `gltf_pack.pack` assigns every index in one final pass and "
               "lays out the binary buffer; `to_glb` serialises. `mpmlc bake` writes the "
               "bytes atomically (`atomic`).\n")
    out.append("```text")
    out.append(f"nodes {len(gltf.nodes)}, meshes {len(gltf.meshes)}, skins {len(gltf.skins)}, "
               f"accessors {len(gltf.accessors)}, bufferViews {len(gltf.bufferViews)}, "
               f"animations {len(gltf.animations)}")
    out.append(f"animation {animation.name!r}: {len(animation.channels)} channels, "
               f"{len(animation.samplers)} samplers")
    out.append(f"binary buffer {len(blob)} bytes; .glb {len(data)} bytes")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hello.glb"
        path.write_bytes(data)
        import pygltflib

        back = pygltflib.GLTF2().load(str(path))
        out.append(f"read back with pygltflib: {len(back.nodes)} nodes, scene extras "
                   f"keys {sorted(back.scenes[0].extras['mpmlc'])}")
    out.append("```\n")
    from mpmlc.bake.options import BakeOptions
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake

    with tempfile.TemporaryDirectory() as tmp:
        written = Path(tmp) / "hello.glb"
        assert bake(SAMPLE, FrontOptions(), BakeOptions(written), Sink()) is not None
        assert written.read_bytes() == data, "pipeline.bake wrote other bytes"
    out.append(f"`mpmlc bake {rel} -o hello.glb` writes these same {len(data)} bytes "
               "(checked by the script: the same input gives the same bytes).\n")
    return "\n".join(_wrap(line) for line in out)


def _wrap(text: str) -> str:
    """Wrap prose paragraphs at 90 columns; leave code blocks and tables alone."""
    if "\n" in text or text.startswith(("```", "|", " ")) or len(text) <= 90:
        return text
    import textwrap

    return textwrap.fill(text, 90, break_on_hyphens=False, break_long_words=False)


PROSE_HEAD = """\
<!-- Generated by docs/gen_walkthrough.py (the prose lives there too): do not edit.
     Rewrite with: .venv/bin/python docs/gen_walkthrough.py -->

# Architecture

mpmlc is a compiler: a document goes one way through a few stages, each in a package of
its own, and each stage takes typed values and returns new ones (frozen dataclasses with
tuples; numpy arrays between timeline, motion and bake, with shapes and dtypes in the
docstrings). The design notes it follows are in the repository's `DESIGN.md`
(sqlglot, Jinja2, mypy, glTF-Blender-IO as models).

## The stages and their data (`mpmlc/pipeline.py`)

`pipeline.py` states the order once; `cli.py` builds each stage's options and calls it:

```
            front                 library                     timeline
 .mpml ──────────────▶ Document ──────────────▶ Library ──────────────────▶ Timeline
  (xmlsafe, schema,    (frozen model;          (per library file:          (per entity:
   build, calls,        each Action's call      skeleton, mesh, motions     segments, state
   checks, resolve)     bound once into an      as arrays; per entity       curves;
                        ActionNode)             model: the library          trace, captions)
                                                retargeted onto it)
                                                                                  │ bake
                                              .glb/.gltf, trace, captions ◀───────┘
                                              (evaluate: poses per frame with motion;
                                               gltf_writer + gltf_pack; atomic write)
```

| stage | entry point | takes | returns | options |
|---|---|---|---|---|
| front | `front.load_document(path, sink, ...)` | a file | `front.model.Document` (actions carry `front.nodes` nodes) | `front.options.FrontOptions` |
| library | `library.load_library(path, sink)`; `library.model.body_for(library, model, models, sink, span)` | a library file; an entity's model | `library.types.Library`; the library on the model's skeleton (its body) | none |
| timeline | `timeline.build_timeline(document, libraries, options, sink)` | `Document`, libraries by path (and by entity name for a body) | `timeline.types.Timeline` | `timeline.options.TimelineOptions` |
| bake | `bake.bake_timeline(timeline, options, sink, progress)` | `Timeline` | the written files | `bake.options.BakeOptions` |

| `pipeline` function | stages it runs | returns |
|---|---|---|
| `validate(path, FrontOptions, sink)` | front | `Document` or None |
| `simulate(path, FrontOptions, TimelineOptions, sink)` | front, library (each distinct library once, then each entity's model as its body: `entity_bodies`, once per library and model), timeline | `Timeline` or None |
| `bake(path, FrontOptions, BakeOptions, sink, progress)` | simulate, then bake | the `Timeline` once the files are written |
| `lint(paths, sink)` | the library's lint rules | nothing (diagnostics in the sink) |

Every stage reports problems as `Diagnostic` values in a `Sink` passed to it and returns
None when going on would be pointless; only `cli.py` renders diagnostics (text, json,
sarif), prints and exits. Options are frozen dataclasses, one per stage, in the stage's
own `options.py`; never dictionaries or globals. The document's password-like values
travel as `Document.secrets` and `Timeline.secrets` and are masked in every output (the
sink's redaction set masks diagnostics). Heavy imports (numpy, pygltflib) happen inside
the functions that need them, so `mpmlc validate` starts fast. A library that loaded with
no diagnostic is kept on disk (`library/cache.py`: JSON and raw arrays under a key of
the content of every file it reads), so a later run reads one file instead of its footage.

Inside the timeline stage, `scheduler.py` runs the event loop and the tasks, and its rooms
are: `runs.py` (task and action runs, `Literal` statuses changed by explicit calls),
`sync.py` (start references), `verbs.py` (what each verb does: a `match` on the action
node), `align.py` and `passes.py` (aligned gestures, planned in passes), `body.py`
(gestures, interruptions, transitions as segments), `clock.py`, `state.py`; `verbs.py`
asks `mpmlc.speech` how long a `speak` lasts and when its words begin.

## Extending mpmlc: where things go

- **A verb.** A frozen node class in `front/nodes.py` (with `verb: ClassVar[str]` and its
  typed fields) added to `ActionNode`; its parameters in `front/checks.py`'s
  `SIGNATURES` and its binding in `_node`; one `case` in `timeline/verbs.py`'s
  `start_action` (and in `finish` if its end leaves something behind, as speech leaves
  captions). The `match` ends in `assert_never`, so mypy fails until the new node has
  its case.
- **A diagnostic code.** One line in its group in `diagnostics/codes.py`,
  `NAME: Final = _code("S2xx", "slug", ERROR, "summary")`, named after its slug; use it as
  `sink.error(codes.NAME, ...)`; document it in `docs/diagnostics.md` (a test checks).
  A misspelt name fails at import and in mypy; `Sink.add` refuses a plain string.
- **A bone-map rule** (how a joint of a skeleton is matched to a humanoid bone). The
  library stage owns the names: `library/humanoid.py` has the conventions (one table
  each, in `CONVENTIONS`) and the plain-name rules, `library/bonemap.py` the explicit
  maps; footage is fitted to its library's skeleton by joint name (`library/fitting.py`),
  and a library is carried onto a model through both humanoid maps (`library/model.py`,
  `motion/retarget.py`), so the timeline and bake only ever see skeleton indices. A new
  reader of humanoid maps (a VRM file's) fills a `HumanoidMap`.
- **An output format.** A writer in `bake/` that turns the `Timeline` (and the baked
  poses) into bytes, like `bake/captions.py` or `bake/trace.py`; a field in
  `bake/options.py`'s `BakeOptions` and its option in `cli.py`; one line in
  `bake.render_outputs`, so the file is written with the others by `mpmlc/atomic.py`
  (whole or not at all) and masked like them.
- **A CLI option.** In `cli.py` only; it becomes a field of its stage's options.

## The layering rules

`tests/test_architecture.py` checks them on the source, by reading every module's imports:

- No import cycles: the graph of runtime imports (late imports inside functions
  included, `if TYPE_CHECKING:` ones not) has no cycle.
- `mpmlc/motion/` imports numpy, the standard library's `dataclasses`, `typing`,
  `collections`, `math`, `functools`, `itertools`, and itself only: the mathematics
  knows nothing of XML, glTF, files or the CLI.
- Only `mpmlc/cli.py` imports click or rich.
- `mpmlc/bake/` never imports lxml or xmlschema, of the front end only the model types
  (`mpmlc.front.model`), and no reader (xmlsafe, the library readers, the model loader):
  it writes what the earlier stages read.

And, from `docs/HELPERS.md`: `mpmlc validate` does not import numpy or pygltflib; every
diagnostic code is a named constant in `mpmlc/diagnostics/codes.py`. `.ci/run` runs
`ruff check mpmlc tests` (the rule selection in `pyproject.toml`) and `mypy` (strict)
before the tests; both must report nothing.

## Where the layout differs from DESIGN.md's suggestion

- `mpmlc/xmlsafe.py` (top level, not in `front/`): the safe XML reader (no entities, no
  DTD, no network, bounded size) is shared by the front end and the library reader.
- `mpmlc/atomic.py` (top level): the one writer of files, shared by bake and
  `validate --fix-typography`.
- `mpmlc/paths.py`: where the shipped schemas and bundled resources are, inside the wheel.
- Tools for authors beside the stages: `mpmlc/describe.py` (`mpmlc describe`: a library's
  declaration as Markdown, also docs/gestures.md) and `mpmlc/inspect/` (`mpmlc inspect`:
  footage read by the library stage's readers, analysed with `motion`).
- `mpmlc/resources/girl/`: the bundled character, so that `resourcePath="girl"` works in
  an installed mpmlc with no repository at hand (`samples/characters/girl/` holds the
  script that authors it).
- Motion evaluation is called from `bake/evaluate.py` (the timeline only describes
  segments; each segment's `evaluate(times)` calls into `motion`). The Shepard weights
  and blended phase boundaries of a motion are `MotionData.weights` and
  `MotionData.blended_boundaries` (`library/types.py`), used by the timeline and bake.
- `mpmlc/speech/` (between the front end and the timeline): eSpeak NG through ctypes
  (`espeak.py`), run in a worker process that forks per text (`worker.py`, `serve.py`),
  the voices (`voices.py`), the word timing from the audio (`synth.py`) or estimated
  (`estimate.py`), the mixer of the audio track (`mixer.py`) and the visemes
  (`visemes.py`). The scheduler asks it how long a `speak` lasts; the bake mixes the audio
  and moves the mouths (`bake/audio.py`, `bake/mouth.py`). docs/speech.md describes it.
- `mpmlc/vrm/`: VRM beside the library stage and the bake. In: `vrm/read.py` reads a
  .vrm's humanoid, expressions and look-at without numpy (so `validate` checks them too),
  `vrm/body.py` makes the avatar a body for `library/model.py`, and the skeleton carries
  the whole file (`vrm/avatar.py`'s `VrmAvatar`); the bake keeps that file as it is and
  adds the animation behind it (`bake/avatar.py`). Out: `bake/formats.py` holds the
  output suffixes (`.glb`, `.gltf`, `.vrm`, `.vrma`) and hands a `.vrma` to
  `vrm/animation.py`, which builds a VRM Animation of one agent from the baked poses with
  the bake's own glTF objects (`bake/gltf_pack.py`) and mouth weights (`bake/mouth.py`);
  `vrm/bones.py` is the VRM 1.0 humanoid (names, hierarchy, T-pose). See
  [characters.md](characters.md#vrm-avatars).
- `mpmlc/preview/` is not a stage but a second caller of `pipeline.py` beside `cli.py`:
  `mpmlc preview` bakes through `pipeline.bake` into a private folder, serves the bytes
  and a three.js page (`preview/static/`, three.js vendored), and re-bakes on saves; it
  prints nothing (cli.py reports each bake). See [preview.md](preview.md).

## Packages and modules

Read from the code (each module's first docstring line):

"""

PROSE_WALK = """\
## One document through every stage

Every value below was computed by `docs/gen_walkthrough.py`, calling the stages one after
another exactly as `pipeline.bake` does.

"""


def render() -> str:
    return PROSE_HEAD + module_table() + "\n" + PROSE_WALK + walkthrough()


def main() -> int:
    TARGET.write_text(render(), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
