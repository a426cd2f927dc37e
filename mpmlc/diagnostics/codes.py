"""The registry of every diagnostic code: its slug, default severity and a summary.

Codes are stable and grouped by stage: X1xx XML and schema, S2xx names, types, calls,
bindings, resources, T3xx timeline, LPxxx motion libraries, G5xx output. A code is added
here before it is used (`Sink.add` refuses unknown codes); docs/diagnostics.md lists them
all and a test keeps the two in step.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Code:
    code: str
    slug: str
    severity: str  # "error" | "warning" | "note"; a str so this module imports nothing
    summary: str


_TABLE: tuple[tuple[str, str, str, str], ...] = (
    # --- X1xx: reading XML and the schema --------------------------------------------
    ("X100", "unreadable-file", "error", "the file cannot be read (missing, a directory, no permission)"),
    ("X101", "empty-file", "error", "the file is empty"),
    ("X102", "bad-encoding", "error", "the file is not valid UTF-8 (or its declared encoding)"),
    ("X103", "not-well-formed", "error", "the XML is not well-formed"),
    ("X104", "typographic-markup", "error", "a typographic quote or dash where XML markup needs an ASCII one"),
    ("X105", "dtd-forbidden", "error", "a DOCTYPE, entity declaration or external reference (refused for safety)"),
    ("X106", "too-large", "error", "the document exceeds a size or depth limit"),
    ("X107", "typography-fixed", "note", "--fix-typography rewrote typographic characters to ASCII"),
    ("X110", "schema", "error", "the document is not valid against schema/mpml3d.xsd"),
    ("X111", "unknown-version", "error", "an MPML3D version other than 1.0"),
    ("X112", "min-default-max", "error", "a state parameter whose min <= default <= max does not hold"),
    # --- S2xx: names, calls, types, bindings, resources --------------------------------
    ("S200", "duplicate-name", "error", "two entities, tasks, perceptions, state parameters or action ids share a name"),
    ("S201", "unknown-entity", "error", "an action call addresses an entity that is not declared"),
    ("S202", "unknown-task", "error", "startImmediately names a task that is not declared"),
    ("S203", "unknown-perception", "error", "startOn or signal names a perception that is not declared"),
    ("S204", "unknown-action-id", "error", "a start reference names an action id that is not in the task"),
    ("S205", "bad-sync-reference", "error", "a start reference that is malformed, points forward, or forms a cycle"),
    ("S206", "bad-align", "error", "align without start, on a non-gesture, or naming a phase the motion lacks"),
    ("S210", "call-syntax", "error", "the action text is not a call receiver.verb(args)"),
    ("S211", "unknown-verb", "warning", "an action verb mpmlc does not know (skipped when baking)"),
    ("S212", "arity", "error", "too few or too many arguments for the verb"),
    ("S213", "argument-type", "error", "an argument of the wrong type (string, number, boolean)"),
    ("S214", "unknown-keyword", "error", "a keyword argument the verb or motion does not take"),
    ("S215", "typographic-quotes", "warning", "typographic quotes around a string in action text"),
    ("S216", "bad-number", "error", "a number that is NaN, infinite, negative or out of range where that makes no sense"),
    ("S220", "unknown-motion", "error", "gesture names a motion the entity's library does not have"),
    ("S221", "unknown-adverb", "error", "an adverb (keyword or binding slot) the motion does not have"),
    ("S222", "adverb-range", "warning", "a literal adverb value outside the adverb's min..max (clamped)"),
    ("S223", "unknown-state-parameter", "error", "setStateParameter names a parameter the entity does not have"),
    ("S224", "state-value-range", "warning", "a literal setStateParameter value outside min..max (clamped)"),
    ("S225", "not-a-gesture", "error", "gesture names a secondary motion, or a binding of type secondary names a gesture"),
    ("S230", "bad-mapping", "error", "a binding mapping that is not a list of polynomial coefficients"),
    ("S231", "duplicate-binding", "error", "two bindings into the same motion and slot of one entity"),
    ("S232", "bad-binding-type", "error", "a binding type other than gesture or secondary"),
    ("S240", "bad-property", "error", "a position, orientation or speech_rate property that cannot be read"),
    ("S241", "password-property", "warning", "a password-like property: it is never copied into any output"),
    ("S242", "unknown-property", "note", "a property name mpmlc does not interpret (kept as metadata)"),
    ("S250", "unresolved-resource", "error", "a model or motions resource that is not found"),
    ("S251", "resource-escape", "error", "a resource path that leaves the document folder and every resource folder"),
    ("S252", "bad-library", "error", "the entity's motion library has errors (run lint-phases on it)"),
    ("S253", "no-human-entity", "note", "an entity whose type is not human is a static prop"),
    ("S260", "unused-perception", "note", "a perception that no task starts on"),
    # --- T3xx: the timeline --------------------------------------------------------------
    ("T300", "max-duration", "error", "the timeline runs past --max-duration"),
    ("T301", "perception-storm", "error", "a perception fired more than 1000 times"),
    ("T302", "sync-cycle", "error", "start references that wait on each other"),
    ("T303", "alignment-missed", "warning", "an aligned gesture could not start early enough; the miss in seconds"),
    ("T304", "bad-event", "error", "an outside event that is malformed or names an unknown perception"),
    ("T305", "task-never-runs", "warning", "a task that nothing starts"),
    ("T306", "vital-delay", "note", "an interruption delayed by a vital phase"),
    ("T307", "skipped-verb", "warning", "an action with an unknown verb, skipped"),
    ("T308", "sync-point-cut", "note", "an action synced to a word that an interruption cut from its speech, skipped"),
    # --- LPxxx: motion libraries (spec/library.md) ---------------------------------------
    ("LP001", "library-schema", "error", "the library file is not valid against schema/motion-library.xsd"),
    ("LP002", "footage-unreadable", "error", "a footage file is missing, unreadable, not glTF/BVH, or lacks the named animation"),
    ("LP003", "skeleton-mismatch", "error", "a footage animates a joint the skeleton lacks, or the skeleton is not a tree"),
    ("LP010", "boundary-count", "error", "a sample without exactly n + 1 boundaries for n phases"),
    ("LP011", "boundary-order", "error", "boundaries not strictly increasing, or outside the footage's time range"),
    ("LP012", "short-phase", "warning", "a phase shorter than one frame at 60 fps"),
    ("LP013", "too-few-phases", "error", "a gesture with fewer than 3 phases"),
    ("LP020", "bad-position", "error", "a sample position with the wrong number of coordinates or outside min..max"),
    ("LP021", "same-position", "error", "two samples of one motion at the same position"),
    ("LP022", "expression-hole", "warning", "a point of the adverb box far from every sample"),
    ("LP030", "hold-not-still", "error", "a hold phase whose start and end differ in pose or angular velocity"),
    ("LP031", "vital-entry-exit", "warning", "a vital flag on the first or last phase"),
    ("LP032", "joint-sets-differ", "error", "samples of one motion that animate different joints"),
    ("LP033", "not-from-rest", "warning", "phase 0 does not start, or the last phase does not end, near the rest pose"),
    ("LP040", "loop-seam", "error", "a looping secondary motion that is not C1 at its seam"),
    ("LP041", "bad-values", "error", "NaN or infinite values, or rotation keys that are not unit quaternions"),
    ("LP050", "sign-flip", "warning", "a quaternion track that flips sign between neighbouring keys"),
    # --- G5xx: output -------------------------------------------------------------------------
    ("G500", "output-unwritable", "error", "the output file cannot be written"),
    ("G501", "bad-output-name", "error", "an output path that is not .glb or .gltf"),
    ("G502", "nothing-to-bake", "error", "no human entity with a skeleton to animate"),
    ("G503", "bad-option", "error", "an option value that is out of range (fps, tolerance)"),
    ("G504", "bake-too-large", "error", "a bake that would need more memory or write a larger file than allowed (a long timeline at a high --fps)"),
)

CODES: dict[str, Code] = {row[0]: Code(*row) for row in _TABLE}
