"""Many documents at once: `bake FILE... --out-dir DIR` and `validate FILE...`, `--jobs N`.

Each document is compiled on its own, in a worker process of a pool (or in this process
for one job), with its own sink; a document's bake depends on nothing but the document,
its resources and the options, so its output is the same bytes however the work is split
(across processes here, or across machines by any job runner). Outcomes come back in the
order of the command line, whatever order the workers finish in.
"""

from __future__ import annotations

import os
import signal
import threading
import traceback
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Diagnostic, Severity, Sink, Span, codes
from mpmlc.diagnostics.core import mask
from mpmlc.front.options import FrontOptions
from mpmlc.records import dataclass

if TYPE_CHECKING:  # bake's options import numpy, which validate must not load
    from multiprocessing.context import BaseContext

    from mpmlc.bake.options import BakeOptions
    from mpmlc.library.types import Library


@dataclass(frozen=True)
class Outcome:
    """What one document gave: its exit status (0, 1, or 3 for a bug in mpmlc), its
    diagnostics, the secrets to mask when showing them, and a traceback for --debug."""

    path: Path
    status: int
    diagnostics: tuple[Diagnostic, ...]
    secrets: frozenset[str] = frozenset()
    crash: str | None = None


def default_jobs() -> int:
    """The processors this process may run on (the core count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def output_for(path: Path, out_dir: Path) -> Path:
    """DIR/STEM.glb for a document.

    >>> output_for(Path("talks/intro.mpml"), Path("out")).as_posix()
    'out/intro.glb'
    """
    return out_dir / f"{path.stem}.glb"


def clashes(paths: Sequence[Path], out_dir: Path) -> list[tuple[Path, Path]]:
    """Pairs of documents that would write the same output file.

    >>> clashes([Path("a/x.mpml"), Path("b/x.mpml"), Path("y.mpml")], Path("o"))
    [(PosixPath('a/x.mpml'), PosixPath('b/x.mpml'))]
    """
    seen: dict[Path, Path] = {}
    pairs = []
    for path in paths:
        target = output_for(path, out_dir)
        if target in seen:
            pairs.append((seen[target], path))
        else:
            seen[target] = path
    return pairs


def _outcome(path: Path, body: Callable[[Sink], None], strict: bool) -> Outcome:
    sink = Sink()
    try:
        body(sink)
    except Exception:  # a bug in mpmlc: reported for this document, the others go on
        return Outcome(path, 3, tuple(sink.diagnostics), frozenset(sink.redact),
                       traceback.format_exc())
    failed = sink.has_errors or (strict and bool(sink.warnings))
    return Outcome(path, 1 if failed else 0, tuple(sink.diagnostics), frozenset(sink.redact))


def validate_one(front: FrontOptions, strict: bool, path: Path) -> Outcome:
    from mpmlc.pipeline import validate

    def body(sink: Sink) -> None:
        document = validate(path, front, sink)
        if document is not None:
            sink.redact.update(document.secrets)
    return _outcome(path, body, strict)


class LibraryCache:
    """Load each motion library once for the documents of one chunk (most documents of a
    batch share the bundled girl, whose loading is most of a small document's bake).

    A library is reused only while its file, skeleton, rest-pose and sample footage are
    unchanged (size and modification time); libraries with errors are not kept, so each
    document that uses one reports them."""

    def __init__(self) -> None:
        self._kept: dict[Path, tuple[tuple[tuple[int, int] | None, ...], Library]] = {}

    @staticmethod
    def _signature(library: Library) -> tuple[tuple[int, int] | None, ...]:
        from mpmlc.library.fitting import library_files

        files = [library.decl.path, *library_files(library.decl)]
        stamps = []
        for file in files:
            try:
                info = file.stat()
            except OSError:
                info = None
            stamps.append((info.st_size, info.st_mtime_ns) if info is not None else None)
        return tuple(stamps)

    def __call__(self, path: Path, sink: Sink) -> Library | None:
        from mpmlc.library import load_library

        kept = self._kept.get(path)
        if kept is not None and kept[0] == self._signature(kept[1]):
            return kept[1]
        library = load_library(path, sink)
        if library is not None:
            self._kept[path] = (self._signature(library), library)
        return library


def bake_chunk(front: FrontOptions, options: BakeOptions, out_dir: Path | None, strict: bool,
               paths: Sequence[Path]) -> list[Outcome]:
    """Bake a few documents one after another, sharing their libraries."""
    from mpmlc.pipeline import bake

    cache = LibraryCache()

    def one(path: Path) -> Outcome:
        target = replace(options, output=output_for(path, out_dir)) if out_dir else options

        def body(sink: Sink) -> None:
            bake(path, front, target, sink, load=cache)
        return _outcome(path, body, strict)
    return [one(path) for path in paths]


def _worker_init() -> None:
    """SIGTERM unwinds a worker (SystemExit), so its atomic writer removes its temporary
    files (the worker may come from a fork server and not inherit the CLI's handler)."""
    def handler(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)  # quietly, even when idle between documents
    signal.signal(signal.SIGTERM, handler)


def _context() -> BaseContext:
    from multiprocessing import get_context  # only with workers: 15 ms a one-file run skips

    # fork is fastest and safe while this process has one thread (the CLI's case); with
    # more, a fork server gives clean workers that import mpmlc once each
    if os.name != "posix":
        return get_context()
    return get_context("fork" if threading.active_count() == 1 else "forkserver")


def chunks(paths: Sequence[Path], jobs: int) -> list[list[int]]:
    """The indices of the paths dealt round-robin into `jobs` chunks: one chunk per
    worker, so each loads a library once, and long and short documents (often sorted by
    name) spread over the workers.

    >>> chunks([Path(str(i)) for i in range(5)], 2)
    [[0, 2, 4], [1, 3]]
    """
    return [list(range(k, len(paths), jobs)) for k in range(min(jobs, len(paths)))]


def run(job: Callable[[Sequence[Path]], list[Outcome]], paths: Sequence[Path],
        jobs: int) -> list[Outcome]:
    """Run `job` on chunks of the paths, `jobs` chunks at a time; the outcomes in the
    order of `paths`.

    On an interrupt the pending chunks are cancelled and the running ones stopped (each
    removes its partial output), then the interrupt goes on up."""
    if jobs <= 1 or len(paths) <= 1:
        return job(paths)
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=min(jobs, len(paths)), mp_context=_context(),
                               initializer=_worker_init)
    dealt = chunks(paths, jobs)
    futures = [pool.submit(job, [paths[i] for i in chunk]) for chunk in dealt]
    try:
        done = {i: o for chunk, future in zip(dealt, futures)
                for i, o in zip(chunk, future.result())}
    except BaseException:
        for future in futures:
            future.cancel()
        for process in list(pool._processes.values()):  # no public way to stop them
            process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return [done[i] for i in range(len(paths))]


def validate_chunk(front: FrontOptions, strict: bool, paths: Sequence[Path]) -> list[Outcome]:
    return [validate_one(front, strict, path) for path in paths]


def validate_many(paths: Sequence[Path], front: FrontOptions, strict: bool,
                  jobs: int) -> list[Outcome]:
    return run(partial(validate_chunk, front, strict), paths, jobs)


def bake_many(paths: Sequence[Path], front: FrontOptions, options: BakeOptions,
              out_dir: Path | None, strict: bool, jobs: int) -> list[Outcome]:
    return run(partial(bake_chunk, front, options, out_dir, strict), paths, jobs)


def usage_problem(paths: Sequence[Path], output: Path | None, out_dir: Path | None,
                  one_file_outputs: bool) -> str | None:
    """Why a `bake FILE... --out-dir DIR` command line cannot run (exit 2), or None."""
    if out_dir is None or output is not None:
        return "many FILEs are baked with --out-dir DIR (not -o)"
    if one_file_outputs:
        return "--trace and --captions name one file: bake the documents that need them " \
               "one at a time"
    for first, second in clashes(paths, out_dir):
        return f"{first} and {second} would both write {output_for(second, out_dir)}"
    return None


def make_out_dir(out_dir: Path, sink: Sink) -> None:
    """The output folder, made if missing; G500 when it cannot be."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        sink.error(codes.OUTPUT_UNWRITABLE,
                   f"cannot make the output folder: {exc.strerror or exc}", Span(str(out_dir)))


def summary_line(outcomes: Sequence[Outcome], out_dir: Path) -> str:
    """The last line of a batch bake.

    >>> summary_line([Outcome(Path("a.mpml"), 0, ()), Outcome(Path("b.mpml"), 1, ())],
    ...              Path("out"))
    'baked 1 of 2 documents into out; 1 failed'
    """
    failed = sum(1 for o in outcomes if o.status)
    return (f"baked {len(outcomes) - failed} of {len(outcomes)} document"
            f"{'s' * (len(outcomes) != 1)} into {out_dir}" + (f"; {failed} failed" if failed
                                                              else ""))


def collect(outcomes: Sequence[Outcome], sink: Sink) -> None:
    """Every document's diagnostics and secrets into one sink, in the documents' order."""
    for outcome in outcomes:
        sink.diagnostics.extend(outcome.diagnostics)
        sink.redact.update(outcome.secrets)


def worst(outcomes: Sequence[Outcome]) -> int:
    """The exit status of the batch: the worst of its documents' (3 > 1 > 0)."""
    return max((o.status for o in outcomes), default=0)


def failure_line(outcome: Outcome) -> str:
    """One line for a document that failed: its first error where an editor finds it,
    and the counts (the whole report: bake the document alone)."""
    errors = [d for d in outcome.diagnostics if d.severity is Severity.ERROR]
    warnings = [d for d in outcome.diagnostics if d.severity is Severity.WARNING]
    if outcome.status == 3:
        return f"{outcome.path}: internal error in mpmlc; run it alone with --debug"
    counts = (f"{len(errors)} error{'s' * (len(errors) != 1)}, "
              f"{len(warnings)} warning{'s' * (len(warnings) != 1)}")
    first = min(errors or warnings, key=Diagnostic.sort_key)
    span = first.span
    where = f":{span.line}:{span.column}" if span is not None and span.line else ""
    return (f"{outcome.path}{where}: {first.severity.value}[{first.code}]: "
            f"{mask(first.message, outcome.secrets)} [{counts}]")


def crash_messages(outcomes: Sequence[Outcome], debug: bool) -> list[str]:
    """What to print for each document mpmlc itself failed on (exit 3): which, and the
    traceback with --debug."""
    messages = []
    for outcome in outcomes:
        if outcome.status == 3:
            if debug and outcome.crash:
                messages.append(outcome.crash)
            messages.append(f"mpmlc: internal error on {outcome.path}; run again with --debug "
                            "to see the traceback\n")
    return messages
