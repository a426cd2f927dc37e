"""The `mpmlc` command line: the only module that prints, renders with rich, or exits.

Exit status (cli.md): 0 no errors; 1 errors in the input; 2 bad usage; 3 an internal
error (one line, and `--debug` for the traceback).
"""

from __future__ import annotations

import math
import os
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn, TypeVar, overload

import click

from mpmlc import __version__
from mpmlc.diagnostics import Diagnostic, Severity, Sink, Span, codes
from mpmlc.diagnostics.lines import split_lines
from mpmlc.diagnostics.render import (
    SourceCache,
    plain,
    render_json,
    render_sarif,
    render_text,
    summary,
)

F = TypeVar("F", bound=Callable[..., Any])

_STYLES = {"error": "bold red", "warning": "bold yellow", "note": "bold cyan",
           "location": "bold", "gutter": "blue", "hint": "bold green"}


@dataclass(frozen=True)
class Report:
    """How diagnostics are shown: built once from the common options."""

    format: str = "text"
    strict: bool = False
    max_errors: int = 0  # 0 = no limit
    quiet: bool = False
    verbose: bool = False
    color: bool = True
    debug: bool = False


@overload
def _report_options(func: F) -> F: ...
@overload
def _report_options(func: None = None, *, format_help: str = ...) -> Callable[[F], F]: ...
def _report_options(func: F | None = None, *,
                    format_help: str = "How to print diagnostics.") -> Any:
    """The options every checking command shares (cli.md, 'Common options').

    Used bare (`@_report_options`) or with a command-specific `--format` help."""
    if func is None:
        return lambda f: _report_options(f, format_help=format_help)
    options = [
        click.option("--format", "fmt", type=click.Choice(["text", "json", "sarif"]),
                     default="text", show_default=True, help=format_help),
        click.option("--strict", is_flag=True, help="Treat warnings as errors (exit 1)."),
        click.option("--max-errors", type=click.IntRange(min=0), default=0, show_default=True,
                     help="Stop showing diagnostics after N errors (0: show all)."),
        click.option("--quiet", "-q", is_flag=True,
                     help="Show errors only, and no summary line."),
        click.option("--verbose", "-v", is_flag=True, help="Show notes too."),
        click.option("--no-color", is_flag=True,
                     help="Plain text output (NO_COLOR is honoured too)."),
        click.option("--debug", is_flag=True, help="Show internal tracebacks."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _resource_option(func: F) -> F:
    return click.option(
        "--resources", "resource_dirs", multiple=True,
        type=click.Path(file_okay=False, path_type=Path),
        help="A folder to look up resources in, after the document's folder "
             "(repeatable; bundled resources come last).")(func)


def _make_report(fmt: str, strict: bool, max_errors: int, quiet: bool, verbose: bool,
                 no_color: bool, debug: bool) -> Report:
    color = not no_color and "NO_COLOR" not in os.environ
    return Report(fmt, strict, max_errors, quiet, verbose, color, debug)


def _visible(report: Report, diagnostics: Sequence[Diagnostic]) -> list[Diagnostic]:
    shown = [d for d in diagnostics
             if d.severity is Severity.ERROR
             or (d.severity is Severity.WARNING and not report.quiet)
             or (d.severity is Severity.NOTE and report.verbose and not report.quiet)]
    if report.max_errors:
        limited, errors = [], 0
        for d in shown:
            if d.severity is Severity.ERROR:
                errors += 1
                if errors > report.max_errors:
                    break
            limited.append(d)
        shown = limited
    return shown


def _emit(report: Report, sink: Sink) -> int:
    """Print the sink's diagnostics once and return the exit status they call for."""
    ordered = sorted(sink.diagnostics, key=Diagnostic.sort_key)
    shown = _visible(report, ordered)
    if report.format == "json":
        click.echo(render_json(shown))
    elif report.format == "sarif":
        click.echo(render_sarif(shown))
    else:
        blocks = render_text(shown, SourceCache(sink.redact))
        if report.color:
            from rich.console import Console
            from rich.text import Text

            console = Console(stderr=True, highlight=False, soft_wrap=True)
            for block in blocks:
                text = Text()
                for chunk, style in block:
                    text.append(chunk, style=_STYLES.get(style, ""))
                console.print(text, end="")
        else:
            click.echo(plain(blocks), nl=False, err=True)
        if not report.quiet and shown:  # notes hidden without -v: nothing to sum up
            click.echo(summary(ordered) + (
                f" (showing the first {report.max_errors} error{'s' * (report.max_errors != 1)})"
                if report.max_errors and len(sink.errors) > report.max_errors else ""), err=True)
    failed = sink.has_errors or (report.strict and bool(sink.warnings))
    return 1 if failed else 0


def _run(report: Report, body: Callable[[Sink], None]) -> NoReturn:
    """Run a command body with a fresh sink; turn bugs into exit 3, never a traceback."""
    sink = Sink()
    try:
        body(sink)
    except KeyboardInterrupt:
        click.echo("mpmlc: interrupted", err=True)
        sys.exit(130)
    except SystemExit:
        raise
    except Exception as exc:  # a bug in mpmlc, not in the input
        if report.debug:
            traceback.print_exc()
        else:
            click.echo(f"mpmlc: internal error ({type(exc).__name__}); "
                       "run again with --debug to see the traceback", err=True)
        sys.exit(3)
    sys.exit(_emit(report, sink))


def _terminate_as_interrupt() -> None:
    """SIGTERM unwinds like Ctrl-C, so atomic writers remove their temporary files."""
    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mpmlc")
def main() -> None:
    """mpmlc compiles MPML3D presentations by 3D conversational agents into glTF 2.0.

    Start with `mpmlc validate talk.mpml`, then `mpmlc bake talk.mpml -o talk.glb`
    and open the result in any glTF viewer. Shell completion for bash:
    `eval "$(_MPMLC_COMPLETE=bash_source mpmlc)"` (zsh: zsh_source, fish: fish_source).
    """


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
@_resource_option
@click.option("--fix-typography", is_flag=True,
              help="Rewrite typographic quotes and dashes to ASCII in place (atomically).")
@_report_options
def validate(files: tuple[Path, ...], resource_dirs: tuple[Path, ...], fix_typography: bool,
             **common: Any) -> None:
    """Check MPML3D documents: XML, schema, names, calls, bindings, resources."""
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import validate as run_validate

    report = _make_report(**common)
    options = FrontOptions(tuple(resource_dirs), fix_typography)

    def body(sink: Sink) -> None:
        for path in files:
            document = run_validate(path, options, sink)
            if document is not None:
                sink.redact.update(document.secrets)
    _run(report, body)


def _parse_event(text: str) -> tuple[str, float] | None:
    name, sep, when = text.rpartition("@")
    if not sep or not name:
        return None
    try:
        seconds = float(when)
    except ValueError:
        return None
    if not math.isfinite(seconds) or seconds < 0:
        return None
    return name.strip(), seconds


def _event_option(ctx: click.Context, param: click.Parameter,
                  values: tuple[str, ...]) -> tuple[tuple[str, float], ...]:
    events = []
    for value in values:
        parsed = _parse_event(value)
        if parsed is None:
            raise click.BadParameter(f"{value!r} is not NAME@SECONDS (seconds >= 0)")
        events.append(parsed)
    return tuple(events)


def _read_events_file(path: Path | None, sink: Sink) -> tuple[tuple[str, float], ...]:
    """One NAME@SECONDS a line; blank lines and '#' comments are skipped."""
    if path is None:
        return ()
    try:
        lines = split_lines(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        sink.error(codes.BAD_EVENT, f"cannot read the events file: {exc.__class__.__name__}",
                   Span(str(path)))
        return ()
    events = []
    for number, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        parsed = _parse_event(text)
        if parsed is None:
            sink.error(codes.BAD_EVENT,
                       f"'{text}' is not NAME@SECONDS", Span.at(str(path), number, 1,
                       len(line)), hint="for example: user_waves@12.5")
        else:
            events.append(parsed)
    return tuple(events)


def _timeline_options(event: tuple[tuple[str, float], ...], events_file: Path | None,
                      max_duration: float, sink: Sink) -> Any:
    from mpmlc.timeline.options import TimelineOptions

    events = tuple(event) + _read_events_file(events_file, sink)
    return TimelineOptions(tuple(sorted(events, key=lambda e: e[1])), max_duration)


def _timeline_flags(func: F) -> F:
    func = click.option("--max-duration", type=click.FloatRange(min=0.1, max=86400.0),
                        default=3600.0, show_default=True,
                        help="Refuse a timeline longer than this many seconds.")(func)
    func = click.option("--events", "events_file",
                        type=click.Path(dir_okay=False, path_type=Path),
                        help="A file of outside events, NAME@SECONDS a line.")(func)
    func = click.option("--event", multiple=True, callback=_event_option, metavar="NAME@SECONDS",
                        help="Fire a perception from outside: NAME@SECONDS (repeatable).")(func)
    return func


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="The glTF to write: .glb (binary) or .gltf (embedded buffer).")
@_resource_option
@_timeline_flags
@click.option("--fps", type=click.FloatRange(min=1.0, max=240.0), default=30.0,
              show_default=True, help="Frames per second of the baked animation.")
@click.option("--tolerance", type=click.FloatRange(min=0.0, max=0.5), default=0.0,
              show_default=True,
              help="Key reduction: drop keys reproduced within this many radians.")
@click.option("--trace", type=click.Path(dir_okay=False, path_type=Path),
              help="Also write the timeline as JSON.")
@click.option("--captions", type=click.Path(dir_okay=False, path_type=Path),
              help="Also write speak/write captions as WebVTT.")
@click.option("--no-secondary", is_flag=True, help="Leave out breathing and swaying.")
@_report_options
def bake(file: Path, output: Path, resource_dirs: tuple[Path, ...],
         event: tuple[tuple[str, float], ...], events_file: Path | None, max_duration: float,
         fps: float, tolerance: float, trace: Path | None, captions: Path | None,
         no_secondary: bool, **common: Any) -> None:
    """Compile a presentation into a glTF 2.0 animation (.glb or .gltf)."""
    from mpmlc.bake.options import BakeOptions
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake as run_bake

    report = _make_report(**common)
    if output.suffix.lower() not in (".glb", ".gltf"):
        raise click.BadParameter(f"'{output}' must end in .glb or .gltf", param_hint="-o")
    _check_output_paths(file, (("-o", output), ("--trace", trace), ("--captions", captions)))

    def body(sink: Sink) -> None:
        _terminate_as_interrupt()  # inside _run, so a signal right after it is handled
        timeline = _timeline_options(event, events_file, max_duration, sink)
        if sink.has_errors:
            return
        options = BakeOptions(output, fps, tolerance, trace, captions, not no_secondary,
                              timeline, strict=report.strict)
        with _progress(report) as progress:
            run_bake(file, FrontOptions(tuple(resource_dirs)), options, sink, progress)
    _run(report, body)


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file: the same path once resolved, or, when both exist,
    the same inode (a hard link, a case-insensitive file system)."""
    try:
        if a.resolve() == b.resolve():
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except (OSError, RuntimeError):
        return False


def _check_output_paths(document: Path, outputs: Sequence[tuple[str, Path | None]]) -> None:
    """Two outputs on one path, or an output on the input document, is a usage error
    (exit 2), found before anything is read or written: the last one written would win."""
    given = [(flag, path) for flag, path in outputs if path is not None]
    for i, (flag, path) in enumerate(given):
        if _same_file(path, document):
            raise click.UsageError(f"{flag} '{path}' is the input document; choose another "
                                   "output path")
        for other_flag, other in given[:i]:
            if _same_file(path, other):
                raise click.UsageError(f"{other_flag} and {flag} name the same file "
                                       f"'{path}'; give each output its own path")


class _progress:
    """A rich progress bar on a TTY (and not in --quiet); otherwise nothing."""

    def __init__(self, report: Report) -> None:
        self.enabled = sys.stderr.isatty() and not report.quiet and report.format == "text"
        self._bar: Any = None

    def __enter__(self) -> Callable[[float], None] | None:
        if not self.enabled:
            return None
        from rich.progress import Progress

        self._bar = Progress(transient=True)
        self._bar.start()
        task = self._bar.add_task("baking", total=1.0)
        return lambda fraction: self._bar.update(task, completed=fraction)

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@_resource_option
@_timeline_flags
@_report_options(format_help="text: the timeline as a table; json: the trace document "
                 "(as bake --trace writes it), with diagnostics as text on stderr; "
                 "sarif: diagnostics only.")
def simulate(file: Path, resource_dirs: tuple[Path, ...], event: tuple[tuple[str, float], ...],
             events_file: Path | None, max_duration: float, **common: Any) -> None:
    """Print the timeline bake would produce, without writing glTF."""
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import simulate as run_simulate

    report = _make_report(**common)

    def body(sink: Sink) -> None:
        options = _timeline_options(event, events_file, max_duration, sink)
        if sink.has_errors:
            return
        timeline = run_simulate(file, FrontOptions(tuple(resource_dirs)), options, sink)
        if timeline is None:
            return
        if report.format == "json":
            # the same document `bake --trace` writes, at bake's default frame rate
            from mpmlc.bake.trace import trace_bytes

            click.echo(trace_bytes(timeline, 30.0, __version__, timeline.secrets).decode("utf-8"),
                       nl=False)
        elif report.format == "text":
            _print_timeline(timeline, report, timeline.secrets)
    # json mode prints the trace on stdout, so diagnostics go as text on stderr
    _run(Report(**{**report.__dict__, "format": "text"}) if report.format == "json" else report,
         body)


def _print_timeline(timeline: Any, report: Report, secrets: frozenset[str]) -> None:
    from rich.console import Console
    from rich.table import Table

    from mpmlc.diagnostics.core import mask_all

    table = Table(title=f"timeline: {timeline.duration:.2f} s")
    for column in ("time", "entity", "task", "action", "event", "detail"):
        table.add_column(column, justify="right" if column == "time" else "left")
    for row in mask_all(timeline.trace_json(), secrets):
        detail = ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in row.items()
                           if k not in ("time", "entity", "task", "action", "event"))
        table.add_row(f"{row['time']:.3f}", row["entity"], row["task"] or "",
                      row["action"] or "", row["event"], detail)
    Console(no_color=not report.color, width=160).print(table)


@main.command(name="lint-phases")
@click.argument("libraries", nargs=-1, required=True, type=click.Path(path_type=Path))
@_report_options
def lint_phases(libraries: tuple[Path, ...], **common: Any) -> None:
    """Check motion libraries: phases, boundaries, samples, footage (library.md)."""
    from mpmlc.pipeline import lint

    report = _make_report(**common)
    _run(report, lambda sink: lint(tuple(libraries), sink))


@main.command()
@click.argument("name", type=click.Choice(["mpml3d", "library"]), default="mpml3d")
def schema(name: str) -> None:
    """Print the path of a shipped XSD (for XML editors)."""
    from mpmlc.paths import schema_path

    try:
        click.echo(str(schema_path(name)))
    except (FileNotFoundError, KeyError):
        click.echo(f"mpmlc: the {name} schema is not shipped with this installation "
                   "(reinstall mpmlc)", err=True)
        sys.exit(3)
