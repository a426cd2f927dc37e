"""The registry of every diagnostic code: its slug, default severity and a summary.

Codes are stable and grouped by stage: X1xx XML and schema, S2xx names, types, calls,
bindings, resources, T3xx timeline, LPxxx motion libraries, G5xx output. docs/diagnostics.md
lists them all and a test keeps the two in step.

Each code is a named constant (mypy's ``errorcodes.py``): stages write
``sink.error(codes.UNKNOWN_ENTITY, ...)``, so a misspelt name fails at import and in mypy,
never at run time. Adding a code is one line in its group below, named after its slug.
A `Code` is a ``str`` (its id, ``"S201"``), so it compares, sorts and renders as the id.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final, Literal

SeverityName = Literal["error", "warning", "note"]  # a str so this module imports nothing
ERROR: Final = "error"
WARNING: Final = "warning"
NOTE: Final = "note"


class Code(str):
    """A registered diagnostic code: the id itself, with its slug, severity and summary."""

    slug: str
    severity: SeverityName
    summary: str

    def __new__(cls, code: str, slug: str, severity: SeverityName, summary: str) -> Code:
        self = super().__new__(cls, code)
        self.slug, self.severity, self.summary = slug, severity, summary
        return self

    @property
    def code(self) -> str:
        return str(self)

    def __reduce__(self) -> tuple[Callable[[str], Code], tuple[str]]:
        # pickled (to and from a batch's worker processes) as its id: the registered one
        return registered, (str(self),)


CODES: dict[str, Code] = {}
"""Every code by its id, in the order of this file."""


def registered(code: str) -> Code:
    """The registered Code of an id (KeyError for an unknown one).

    >>> import pickle
    >>> pickle.loads(pickle.dumps(UNKNOWN_VERB)) is UNKNOWN_VERB
    True
    """
    return CODES[code]


_SLUGS: set[str] = set()  # every registered slug (a set: 100 codes checked at import)


def _code(code: str, slug: str, severity: SeverityName, summary: str) -> Code:
    if code in CODES or slug in _SLUGS:
        raise ValueError(f"diagnostic code {code} ({slug}) registered twice")  # a bug
    CODES[code] = Code(code, slug, severity, summary)
    _SLUGS.add(slug)
    return CODES[code]


# --- X1xx: reading XML and the schema ------------------------------------------------------
UNREADABLE_FILE: Final = _code(
    "X100", "unreadable-file", ERROR,
    "the file cannot be read (missing, a directory, no permission)")
EMPTY_FILE: Final = _code("X101", "empty-file", ERROR, "the file is empty")
BAD_ENCODING: Final = _code(
    "X102", "bad-encoding", ERROR, "the file is not valid UTF-8 (or its declared encoding)")
NOT_WELL_FORMED: Final = _code("X103", "not-well-formed", ERROR, "the XML is not well-formed")
TYPOGRAPHIC_MARKUP: Final = _code(
    "X104", "typographic-markup", ERROR,
    "a typographic quote or dash where XML markup needs an ASCII one")
DTD_FORBIDDEN: Final = _code(
    "X105", "dtd-forbidden", ERROR,
    "a DOCTYPE, entity declaration or external reference (refused for safety)")
TOO_LARGE: Final = _code("X106", "too-large", ERROR, "the document exceeds a size or depth limit")
TYPOGRAPHY_FIXED: Final = _code(
    "X107", "typography-fixed", NOTE, "--fix-typography rewrote typographic characters to ASCII")
SCHEMA: Final = _code(
    "X110", "schema", ERROR, "the document is not valid against schema/mpml3d.xsd")
UNKNOWN_VERSION: Final = _code("X111", "unknown-version", ERROR, "an MPML3D version other than 1.0")
MIN_DEFAULT_MAX: Final = _code(
    "X112", "min-default-max", ERROR, "a state parameter whose min <= default <= max does not hold")
# --- S2xx: names, calls, types, bindings, resources ----------------------------------------
DUPLICATE_NAME: Final = _code(
    "S200", "duplicate-name", ERROR,
    "two entities, tasks, perceptions, state parameters or action ids share a name")
UNKNOWN_ENTITY: Final = _code(
    "S201", "unknown-entity", ERROR, "an action call addresses an entity that is not declared")
UNKNOWN_TASK: Final = _code(
    "S202", "unknown-task", ERROR, "startImmediately names a task that is not declared")
UNKNOWN_PERCEPTION: Final = _code(
    "S203", "unknown-perception", ERROR,
    "startOn or signal names a perception that is not declared")
UNKNOWN_ACTION_ID: Final = _code(
    "S204", "unknown-action-id", ERROR,
    "a start reference names an action id that is not in the task")
BAD_SYNC_REFERENCE: Final = _code(
    "S205", "bad-sync-reference", ERROR,
    "a start reference that is malformed, points forward, or forms a cycle")
BAD_ALIGN: Final = _code(
    "S206", "bad-align", ERROR,
    "align without start, on a non-gesture, or naming a phase the motion lacks")
CALL_SYNTAX: Final = _code(
    "S210", "call-syntax", ERROR, "the action text is not a call receiver.verb(args)")
UNKNOWN_VERB: Final = _code("S211", "unknown-verb", ERROR, "an action verb mpmlc does not know")
ARITY: Final = _code("S212", "arity", ERROR, "too few or too many arguments for the verb")
ARGUMENT_TYPE: Final = _code(
    "S213", "argument-type", ERROR, "an argument of the wrong type (string, number, boolean)")
UNKNOWN_KEYWORD: Final = _code(
    "S214", "unknown-keyword", ERROR, "a keyword argument the verb or motion does not take")
TYPOGRAPHIC_QUOTES: Final = _code(
    "S215", "typographic-quotes", WARNING, "typographic quotes around a string in action text")
BAD_NUMBER: Final = _code(
    "S216", "bad-number", ERROR,
    "a number that is NaN, infinite, negative or out of range where that makes no sense")
UNKNOWN_MOTION: Final = _code(
    "S220", "unknown-motion", ERROR, "gesture names a motion the entity's library does not have")
UNKNOWN_ADVERB: Final = _code(
    "S221", "unknown-adverb", ERROR, "an adverb (keyword or binding slot) the motion does not have")
ADVERB_RANGE: Final = _code(
    "S222", "adverb-range", WARNING,
    "a literal adverb value outside the adverb's min..max (clamped)")
UNKNOWN_STATE_PARAMETER: Final = _code(
    "S223", "unknown-state-parameter", ERROR,
    "setStateParameter names a parameter the entity does not have")
STATE_VALUE_RANGE: Final = _code(
    "S224", "state-value-range", WARNING,
    "a literal setStateParameter value outside min..max (clamped)")
NOT_A_GESTURE: Final = _code(
    "S225", "not-a-gesture", ERROR,
    "gesture names a secondary motion, or a binding of type secondary names a gesture")
BAD_MAPPING: Final = _code(
    "S230", "bad-mapping", ERROR, "a binding mapping that is not a list of polynomial coefficients")
DUPLICATE_BINDING: Final = _code(
    "S231", "duplicate-binding", ERROR, "two bindings into the same motion and slot of one entity")
BAD_BINDING_TYPE: Final = _code(
    "S232", "bad-binding-type", ERROR, "a binding type other than gesture or secondary")
BAD_PROPERTY: Final = _code(
    "S240", "bad-property", ERROR,
    "a position, orientation or speech_rate property that cannot be read")
PASSWORD_PROPERTY: Final = _code(
    "S241", "password-property", WARNING,
    "a password-like property: it is never copied into any output")
UNKNOWN_PROPERTY: Final = _code(
    "S242", "unknown-property", NOTE, "a property name mpmlc does not interpret (kept as metadata)")
UNRESOLVED_RESOURCE: Final = _code(
    "S250", "unresolved-resource", ERROR, "a model or motions resource that is not found")
RESOURCE_ESCAPE: Final = _code(
    "S251", "resource-escape", ERROR,
    "a resource path that leaves the document folder and every resource folder")
BAD_LIBRARY: Final = _code(
    "S252", "bad-library", ERROR, "the entity's motion library has errors (run lint-phases on it)")
NO_HUMAN_ENTITY: Final = _code(
    "S253", "no-human-entity", NOTE, "an entity whose type is not human is a static prop")
MODEL_UNUSABLE: Final = _code(
    "S254", "model-unusable", ERROR,
    "an entity's model has no usable skinned skeleton, or the library cannot be retargeted "
    "onto it")
RETARGET_DROPPED: Final = _code(
    "S255", "retarget-dropped", NOTE,
    "bones of the motion library that the entity's model lacks (their motion is dropped)")
TEXTURES_DROPPED: Final = _code(
    "S256", "textures-dropped", NOTE,
    "the textures of an entity's model are not carried into the bake (their factors are)")
UNUSED_PERCEPTION: Final = _code(
    "S260", "unused-perception", NOTE, "a perception that no task starts on")
VRM_UNREADABLE: Final = _code(
    "S261", "vrm-unreadable", ERROR, "a .vrm model that is not a readable binary glTF")
VRM_NO_HUMANOID: Final = _code(
    "S262", "vrm-no-humanoid", ERROR,
    "a .vrm model without a VRM extension (VRMC_vrm or VRM) or without its humanoid")
VRM_MISSING_BONE: Final = _code(
    "S263", "vrm-missing-bone", ERROR, "a VRM humanoid that lacks a bone VRM requires")
VRM_BAD_BONE: Final = _code(
    "S264", "vrm-bad-bone", ERROR,
    "a VRM humanoid bone with a node index out of range, an unknown name, or given twice")
VRM_MIXED_VERSIONS: Final = _code(
    "S265", "vrm-mixed-versions", ERROR,
    "a VRM file that mixes VRM 0.x and VRM 1.0 (both extensions, or one's layout in the other)")
VRM_BAD_EXPRESSION: Final = _code(
    "S266", "vrm-bad-expression", ERROR,
    "a VRM expression bound to a node, mesh or morph target that does not exist")
VRM_OUTPUT_NOT_VRM: Final = _code(
    "S267", "vrm-output-not-vrm", ERROR,
    "-o x.vrm for an agent whose model is not a VRM avatar")
VRM_CONTENT_DROPPED: Final = _code(
    "S268", "vrm-content-dropped", NOTE,
    "a second VRM avatar in one bake is written as a plain glTF body (factors, no textures)")
ONE_AGENT_OUTPUT: Final = _code(
    "S270", "one-agent-output", ERROR,
    "a .vrma holds one agent and the document animates several: --entity chooses one")
UNKNOWN_OUTPUT_ENTITY: Final = _code(
    "S271", "unknown-output-entity", ERROR, "--entity names no animated entity of the document")
VRMA_NO_HUMANOID: Final = _code(
    "S272", "vrma-no-humanoid", ERROR,
    "a .vrma of an agent whose character has no humanoid hips bone")
# --- T3xx: the timeline --------------------------------------------------------------------
MAX_DURATION: Final = _code("T300", "max-duration", ERROR, "the timeline runs past --max-duration")
PERCEPTION_STORM: Final = _code(
    "T301", "perception-storm", ERROR, "a perception fired more than 1000 times")
SYNC_CYCLE: Final = _code("T302", "sync-cycle", ERROR, "start references that wait on each other")
ALIGNMENT_MISSED: Final = _code(
    "T303", "alignment-missed", WARNING,
    "an aligned gesture could not start early enough; the miss in seconds")
BAD_EVENT: Final = _code(
    "T304", "bad-event", ERROR, "an outside event that is malformed or names an unknown perception")
TASK_NEVER_RUNS: Final = _code("T305", "task-never-runs", WARNING, "a task that nothing starts")
VITAL_DELAY: Final = _code("T306", "vital-delay", NOTE, "an interruption delayed by a vital phase")
SYNC_POINT_CUT: Final = _code(
    "T308", "sync-point-cut", NOTE,
    "an action synced to a word that an interruption cut from its speech, skipped")
INSTANT_RESTYLE: Final = _code(
    "T309", "instant-restyle", WARNING,
    "a zero-second setStateParameter that restyles a playing gesture: its pose jumps")
EVENT_AFTER_END: Final = _code(
    "T310", "event-after-end", WARNING,
    "an outside event that comes after everything has ended (the presentation waits for it)")
NO_SYNTHESISER: Final = _code(
    "T311", "no-synthesiser", WARNING,
    "eSpeak NG cannot be loaded: speech timing is estimated and the bake is silent")
UNKNOWN_VOICE: Final = _code(
    "T312", "unknown-voice", WARNING,
    "a voice that is neither an eSpeak NG voice nor a published voice name; the agent's "
    "default is used")
# --- LPxxx: motion libraries (docs/library.md) ---------------------------------------------
LIBRARY_SCHEMA: Final = _code(
    "LP001", "library-schema", ERROR,
    "the library file is not valid against schema/motion-library.xsd")
FOOTAGE_UNREADABLE: Final = _code(
    "LP002", "footage-unreadable", ERROR,
    "a footage file is missing, unreadable, not glTF/BVH, or lacks the named animation")
SKELETON_MISMATCH: Final = _code(
    "LP003", "skeleton-mismatch", ERROR,
    "a footage animates a joint the skeleton lacks, or the skeleton is not a tree")
BONE_MAP: Final = _code(
    "LP004", "bone-map", ERROR,
    "a bone map names an unknown humanoid bone or joint, names one twice, or leaves a "
    "required bone unmapped")
BAD_REST_POSE: Final = _code(
    "LP005", "bad-rest-pose", ERROR,
    "a declared rest pose whose footage, frame or time cannot be used")
BONE_MAP_USED: Final = _code(
    "LP006", "bone-map-used", NOTE,
    "the humanoid bone map a skeleton was given (lint-phases -v)")
BOUNDARY_COUNT: Final = _code(
    "LP010", "boundary-count", ERROR, "a sample without exactly n + 1 boundaries for n phases")
BOUNDARY_ORDER: Final = _code(
    "LP011", "boundary-order", ERROR,
    "boundaries not strictly increasing, or outside the footage's time range")
SHORT_PHASE: Final = _code(
    "LP012", "short-phase", WARNING, "a phase shorter than one frame at 60 fps")
TOO_FEW_PHASES: Final = _code(
    "LP013", "too-few-phases", ERROR, "a gesture with fewer than 3 phases")
BAD_POSITION: Final = _code(
    "LP020", "bad-position", ERROR,
    "a sample position with the wrong number of coordinates or outside min..max")
SAME_POSITION: Final = _code(
    "LP021", "same-position", ERROR, "two samples of one motion at the same position")
EXPRESSION_HOLE: Final = _code(
    "LP022", "expression-hole", WARNING, "the samples do not cover the adverb box")
HOLD_NOT_STILL: Final = _code(
    "LP030", "hold-not-still", ERROR,
    "a hold phase whose start and end differ in pose or angular velocity")
VITAL_ENTRY_EXIT: Final = _code(
    "LP031", "vital-entry-exit", WARNING, "a vital flag on the first or last phase")
JOINT_SETS_DIFFER: Final = _code(
    "LP032", "joint-sets-differ", ERROR, "samples of one motion that animate different joints")
NOT_FROM_REST: Final = _code(
    "LP033", "not-from-rest", WARNING,
    "phase 0 does not start, or the last phase does not end, near the rest pose")
LOOP_SEAM: Final = _code(
    "LP040", "loop-seam", ERROR, "a looping secondary motion that is not C1 at its seam")
BAD_VALUES: Final = _code(
    "LP041", "bad-values", ERROR,
    "NaN or infinite values, or rotation keys that are not unit quaternions")
SIGN_FLIP: Final = _code(
    "LP050", "sign-flip", WARNING, "a quaternion track that flips sign between neighbouring keys")
TOO_FAST: Final = _code(
    "LP060", "too-fast", WARNING, "a joint turning faster than a human's (per joint group)")
TWIST_RANGE: Final = _code(
    "LP061", "twist-range", WARNING, "a forearm twisted beyond pronation and supination")
OFF_HINGE: Final = _code(
    "LP062", "off-hinge", WARNING, "an elbow or knee bending out of its hinge plane")
STILL_BODY: Final = _code(
    "LP063", "still-body", WARNING, "a gesture that moves nothing but the arms")
HAND_INSIDE: Final = _code(
    "LP064", "hand-inside", WARNING,
    "a hand or finger inside another body part at a still moment")
# --- G5xx: output --------------------------------------------------------------------------
OUTPUT_UNWRITABLE: Final = _code(
    "G500", "output-unwritable", ERROR, "the output file cannot be written")
BAD_OUTPUT_NAME: Final = _code(
    "G501", "bad-output-name", ERROR, "an output path that is not .glb, .gltf, .vrm or .vrma")
NOTHING_TO_BAKE: Final = _code(
    "G502", "nothing-to-bake", ERROR, "no human entity with a skeleton to animate")
BAD_OPTION: Final = _code(
    "G503", "bad-option", ERROR, "an option value that is out of range (fps, tolerance)")
BAKE_TOO_LARGE: Final = _code(
    "G504", "bake-too-large", ERROR,
    "a bake that would need more memory or write a larger file than allowed "
    "(a long timeline at a high --fps)")
BAD_AUDIO_NAME: Final = _code("G505", "bad-audio-name", ERROR, "an --audio path that is not .wav")
NO_MOUTH: Final = _code(
    "G506", "no-mouth", NOTE,
    "a character that speaks but has neither mouth morph targets nor a jaw bone: no lip sync")
AUDIO_WRITTEN: Final = _code(
    "G507", "audio-written", NOTE, "where the bake wrote the audio track (shown with -v)")

# Notes shown without --verbose (not with --quiet): they say that the user's file changed.
ALWAYS_SHOWN: Final = frozenset({TYPOGRAPHY_FIXED})
