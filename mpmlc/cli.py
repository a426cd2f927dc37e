"""The `mpmlc` command line: the only module that prints, renders with rich, or exits.

Exit status (cli.md): 0 no errors; 1 errors in the input; 2 bad usage; 3 an internal
error (one line, and `--debug` for the traceback).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NoReturn, TypeVar

import click

from mpmlc import __version__
from mpmlc.atomic import terminate_as_interrupt as _terminate_as_interrupt
from mpmlc.diagnostics import Diagnostic, Sink
from mpmlc.diagnostics.render import (
    SourceCache,
    plain,
    render_json,
    render_sarif,
    render_text,
    summary,
)
from mpmlc.diagnostics.report import Report, make_report, visible

# OpenBLAS starts a thread per core at numpy's import (0.1 s CPU); mpmlc's tiny matrices use one
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

F = TypeVar("F", bound=Callable[..., Any])

_STYLES = {"error": "bold red", "warning": "bold yellow", "note": "bold cyan",
           "location": "bold", "gutter": "blue", "hint": "bold green"}


def _report_options(*, format_help: str = "How to print diagnostics.",
                    formats: tuple[str, ...] = ("text", "json", "sarif")) -> Callable[[F], F]:
    """The options every checking command shares (cli.md, 'Common options'), with a
    command-specific `--format` help where given."""
    def decorate(func: F) -> F:
        for option in reversed(_report_option_list(format_help, formats)):
            func = option(func)
        return func
    return decorate


def _report_option_list(format_help: str, formats: tuple[str, ...]) -> list[Any]:
    return [
        click.option("--format", "fmt", type=click.Choice(list(formats)),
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


def _complete_mpml(ctx: click.Context, param: click.Parameter, incomplete: str) -> list[Any]:
    """Tab completion of documents: the .mpml files that match, and folders to go into
    (the shell completes those), not every file (.glb, .json, .vtt lie beside them)."""
    from click.shell_completion import CompletionItem

    from mpmlc.paths import documents_matching

    documents = [CompletionItem(name) for name in documents_matching(incomplete)]
    return [CompletionItem(incomplete, type="dir"), *documents]  # dir first: bash resets


def _resource_option(func: F) -> F:
    return click.option(
        "--resources", "resource_dirs", multiple=True,
        type=click.Path(file_okay=False, path_type=Path),
        help="A folder to look up resources in, after the document's folder "
             "(repeatable; bundled resources come last).")(func)


def _jobs_option(func: F) -> F:
    return click.option("--jobs", "-j", type=click.IntRange(min=1), metavar="N",
                        help="Documents at once, each in its own process "
                             "(default: the number of cores).")(func)


def _report_crashes(outcomes: Sequence[Any], report: Report) -> None:
    """A bug in mpmlc on one document of many: say which, and exit 3 after the rest."""
    from mpmlc.batch import crash_messages

    messages = crash_messages(outcomes, report.debug)
    click.echo("".join(messages), err=True, nl=False)
    if messages:
        sys.exit(3)


def _emit(report: Report, sink: Sink) -> int:
    """Print the sink's diagnostics once and return the exit status they call for."""
    ordered = sorted(sink.diagnostics, key=Diagnostic.sort_key)
    shown = visible(report, ordered)
    if report.format == "json":
        click.echo(render_json(shown))
    elif report.format == "sarif":
        click.echo(render_sarif(shown))
    else:
        blocks = render_text(shown, SourceCache(sink.redact))
        if report.color and blocks:  # nothing to print: no rich to import (20 ms)
            from rich.console import Console
            from rich.text import Text

            console = Console(stderr=True, highlight=False, soft_wrap=True)
            for block in blocks:
                console.print(Text.assemble(*((chunk, _STYLES.get(style, ""))
                                              for chunk, style in block)), end="")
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
            import traceback

            traceback.print_exc()
        else:
            click.echo(f"mpmlc: internal error ({type(exc).__name__}); "
                       "run again with --debug to see the traceback", err=True)
        sys.exit(3)
    sys.exit(_emit(report, sink))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mpmlc")
def main() -> None:
    """mpmlc compiles MPML3D presentations by 3D conversational agents into glTF 2.0.

    Start with `mpmlc validate talk.mpml`, then `mpmlc bake talk.mpml -o talk.glb`
    and open the result in any glTF viewer. Shell completion for bash:
    `eval "$(_MPMLC_COMPLETE=bash_source mpmlc)"` (zsh: zsh_source, fish: fish_source).
    """


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path),
                shell_complete=_complete_mpml)
@_resource_option
@click.option("--fix-typography", is_flag=True,
              help="Rewrite typographic quotes and dashes to ASCII in place (atomically).")
@_jobs_option
@_report_options()
def validate(files: tuple[Path, ...], resource_dirs: tuple[Path, ...], fix_typography: bool,
             jobs: int | None, **common: Any) -> None:
    """Check MPML3D documents: XML, schema, names, calls, bindings, resources."""
    from mpmlc import batch
    from mpmlc.front.options import FrontOptions

    report = make_report(**common)
    options = FrontOptions(tuple(resource_dirs), fix_typography)

    def body(sink: Sink) -> None:
        # every document on its own (in worker processes with --jobs), shown together
        outcomes = batch.validate_many(files, options, report.strict,
                                       jobs or batch.default_jobs())
        batch.collect(outcomes, sink)
        _report_crashes(outcomes, report)
    _run(report, body)


def _event_option(ctx: click.Context, param: click.Parameter,
                  values: tuple[str, ...]) -> tuple[tuple[str, float], ...]:
    from mpmlc.timeline.events import parse_event

    bad = [value for value in values if parse_event(value) is None]
    if bad:
        raise click.BadParameter(f"{bad[0]!r} is not NAME@SECONDS (seconds >= 0)")
    return tuple(e for e in map(parse_event, values) if e is not None)


def _timeline_options(event: tuple[tuple[str, float], ...], events_file: Path | None,
                      max_duration: float, sink: Sink) -> Any:
    from mpmlc.timeline.events import timeline_options

    return timeline_options(event, events_file, max_duration, sink)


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
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path),
                shell_complete=_complete_mpml)
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="What to write, by its suffix: .glb (binary glTF), .gltf (embedded "
                   "buffer), .vrm (a VRM avatar's file) or .vrma (VRM Animation of one "
                   "agent); one FILE.")
@click.option("--entity", metavar="NAME", help="Bake this agent only (a .vrm or .vrma holds "
              "one).")
@click.option("--out-dir", type=click.Path(file_okay=False, path_type=Path),
              help="Bake every FILE into DIR/NAME.glb (made if missing); one line per "
                   "failure, exit status the worst.")
@_jobs_option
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
@click.option("--audio", type=click.Path(dir_okay=False, path_type=Path), help="The WAV "
              "of the speech (default: <output stem>.wav, when the document speaks).")
@click.option("--no-audio", is_flag=True, help="Write no audio track.")
@_report_options()
def bake(files: tuple[Path, ...], output: Path | None, entity: str | None,
         out_dir: Path | None, jobs: int | None, resource_dirs: tuple[Path, ...],
         event: tuple[tuple[str, float], ...], events_file: Path | None, max_duration: float,
         fps: float, tolerance: float, trace: Path | None, captions: Path | None,
         no_secondary: bool, audio: Path | None, no_audio: bool, **common: Any) -> None:
    """Compile presentations into glTF 2.0 (.glb, .gltf, a VRM avatar's .vrm) or VRM Animation.

    One FILE with -o OUT; or many with --out-dir DIR, --jobs at a time."""
    from mpmlc.bake.options import BakeOptions
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake as run_bake

    report = make_report(**common)
    _terminate_as_interrupt()
    if out_dir is not None or len(files) > 1:
        _bake_many(files, output, out_dir, jobs, trace, captions, report,
                   lambda sink: _timeline_options(event, events_file, max_duration, sink),
                   lambda timeline: BakeOptions(Path("unused.glb"), fps, tolerance, None, None,
                                                not no_secondary, timeline, entity=entity),
                   FrontOptions(tuple(resource_dirs)))
    if output is None:
        raise click.UsageError("give -o OUT for one FILE, or --out-dir DIR")
    from mpmlc.bake.formats import usage_problem
    from mpmlc.paths import output_collision

    if (bad_name := usage_problem(output, audio)) is not None:
        raise click.BadParameter(bad_name[1], param_hint=bad_name[0])
    file = files[0]

    problem = output_collision(file, (("-o", output), ("--trace", trace),
                                      ("--captions", captions)))
    if problem is not None:  # exit 2 before anything is read or written
        raise click.UsageError(problem)

    def body(sink: Sink) -> None:
        _terminate_as_interrupt()  # inside _run, so a signal right after it is handled
        timeline = _timeline_options(event, events_file, max_duration, sink)
        if sink.has_errors:
            return
        options = BakeOptions(output, fps, tolerance, trace, captions, not no_secondary,
                              timeline, report.strict, audio, no_audio, entity)
        with _progress(report) as progress:
            run_bake(file, FrontOptions(tuple(resource_dirs)), options, sink, progress)
    _run(report, body)


def _bake_many(files: tuple[Path, ...], output: Path | None, out_dir: Path | None,
               jobs: int | None, trace: Path | None, captions: Path | None, report: Report,
               timeline: Callable[[Sink], Any], options: Callable[[Any], Any],
               front: Any) -> NoReturn:
    """bake FILE... --out-dir DIR: one line per failure, a summary, the worst status."""
    from mpmlc import batch

    problem = batch.usage_problem(files, output, out_dir, trace is not None or
                                  captions is not None)
    if problem is not None or out_dir is None:
        raise click.UsageError(problem or "")
    def body(sink: Sink) -> None:  # in _run: an interrupt is 130, a broken pool 3
        timeline_options = timeline(sink)
        if not sink.has_errors:
            batch.make_out_dir(out_dir, sink)
        if sink.has_errors:
            return
        outcomes = batch.bake_many(files, front, options(timeline_options), out_dir,
                                   report.strict, jobs or batch.default_jobs())
        if report.format != "text" or report.verbose:
            batch.collect(outcomes, sink)
            _emit(report, sink)
        for outcome in outcomes:
            if outcome.status and report.format == "text" and not report.verbose:
                click.echo(batch.failure_line(outcome), err=True)
        if not report.quiet and report.format == "text":
            click.echo(batch.summary_line(outcomes, out_dir), err=True)
        _report_crashes(outcomes, report)
        sys.exit(batch.worst(outcomes))
    _run(report, body)


@contextlib.contextmanager
def _progress(report: Report) -> Iterator[Callable[[float], None] | None]:
    """A rich progress bar on a TTY (and not in --quiet); otherwise nothing."""
    if not sys.stderr.isatty() or report.quiet or report.format != "text":
        yield None
        return
    from rich.progress import Progress

    with Progress(transient=True) as bar:
        task = bar.add_task("baking", total=1.0)
        yield lambda fraction: bar.update(task, completed=fraction)


@main.command()
@click.argument("file", type=click.Path(path_type=Path), shell_complete=_complete_mpml)
@_resource_option
@_timeline_flags
@_report_options(format_help="text: the timeline as a table on a terminal, else one "
                 "aligned line per event; tsv: tab-separated, a header first; json: the "
                 "trace document (as bake --trace writes it); sarif: diagnostics only. With "
                 "tsv and json, diagnostics go as text on stderr.",
                 formats=("text", "tsv", "json", "sarif"))
def simulate(file: Path, resource_dirs: tuple[Path, ...], event: tuple[tuple[str, float], ...],
             events_file: Path | None, max_duration: float, **common: Any) -> None:
    """Print the timeline bake would produce, without writing glTF."""
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import simulate as run_simulate

    report = make_report(**common)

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
        elif report.format in ("text", "tsv"):
            _print_timeline(timeline, report, timeline.secrets)
    # json and tsv print the timeline on stdout, so diagnostics go as text on stderr
    _run(Report(**{**report.__dict__, "format": "text"}) if report.format in ("json", "tsv")
         else report, body)


def _print_timeline(timeline: Any, report: Report, secrets: frozenset[str]) -> None:
    """A rich table on a terminal (long cells wrap); elsewhere one line per event, so
    that grep and files keep every event whole; tsv when asked."""
    from mpmlc.timeline.table import COLUMNS, plain, trace_rows, tsv

    rows = trace_rows(timeline, secrets)
    title = f"timeline: {timeline.duration:.2f} s"
    if report.format == "tsv":
        click.echo(tsv(rows), nl=False)
        return
    if not sys.stdout.isatty():
        click.echo(plain(rows, title), nl=False)
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    for column in COLUMNS:
        table.add_column(column, justify="right" if column == "time" else "left")
    for row in rows:
        table.add_row(*row)
    Console(no_color=not report.color, width=160).print(table)


@main.command(name="lint-phases")
@click.argument("libraries", nargs=-1, required=True, type=click.Path(path_type=Path))
@_report_options()
def lint_phases(libraries: tuple[Path, ...], **common: Any) -> None:
    """Check motion libraries: phases, boundaries, samples, footage (library.md)."""
    from mpmlc.pipeline import lint

    report = make_report(**common)
    _run(report, lambda sink: lint(tuple(libraries), sink))


@main.command()
@click.argument("library", metavar="LIB")
@_report_options()
def describe(library: str, **common: Any) -> None:
    """List a motion library's gestures: adverbs, phases, flags, durations (gestures.md).

    LIB is a library.xml, a folder holding one, or a bundled character (`girl`, `ken`)."""
    from mpmlc.describe import describe as run_describe

    def body(sink: Sink) -> None:
        text = run_describe(library, sink)
        if text is not None:
            click.echo(text, nl=False)
    _run(make_report(**common), body)


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--joints", metavar="PATTERNS", default="",
              help="The joints to analyse: names or shell patterns, comma separated "
                   "('Right*,Left*'); default every animated joint but the root.")
@click.option("--animation", help="glTF: the animation to inspect (default: the first).")
@click.option("--scale", type=click.FloatRange(min=1e-6, max=1e6), default=0.01,
              show_default=True, help="BVH: file units to metres.")
@click.option("--rest-at", type=click.FloatRange(min=0.0), metavar="SECONDS",
              help="Measure distance from the pose at this time instead of the file's rest "
                   "pose (BVH rest is the hierarchy's zero pose, often a T-pose).")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Also write the curves and suggested boundaries as an SVG.")
@_report_options(format_help="text: the report with a terminal plot; json: every number "
                 "(the curves too), with diagnostics as text on stderr; sarif: diagnostics only.")
def inspect(file: Path, joints: str, animation: str | None, scale: float,
            rest_at: float | None, plot_path: Path | None, **common: Any) -> None:
    """Look inside footage (BVH, glTF, GLB): joints, frames, root motion, rests, speed."""
    from mpmlc.inspect import InspectOptions, inspect_footage, write_plot

    report = make_report(**common)
    patterns = tuple(p.strip() for p in joints.split(",") if p.strip())
    options = InspectOptions(patterns, animation, scale, rest_at, report.format == "json")

    def body(sink: Sink) -> None:
        result = inspect_footage(file, options, sink)
        if result is None or (plot_path is not None and not write_plot(plot_path, result, sink)):
            return
        if report.format != "sarif":
            click.echo(result.text, nl=False)
    _run(Report(**{**report.__dict__, "format": "text"}) if report.format == "json" else report,
         body)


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


@main.command()
@click.argument("file", type=click.Path(path_type=Path))
@_resource_option
@_timeline_flags
@click.option("--fps", type=click.FloatRange(min=1.0, max=240.0), default=30.0,
              show_default=True, help="Frames per second of the baked animation.")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="The address to listen on; anything else shows the preview to the network.")
@click.option("--port", type=click.IntRange(min=0, max=65535), default=8765,
              show_default=True, help="The port to listen on (0: any free port).")
@click.option("--open", "open_browser", is_flag=True, help="Open the page in the browser.")
def preview(file: Path, resource_dirs: tuple[Path, ...], event: tuple[tuple[str, float], ...],
            events_file: Path | None, max_duration: float, fps: float, host: str, port: int,
            open_browser: bool) -> None:
    """Play the bake in a local web page, re-baked each time a file is saved."""
    from mpmlc.preview import PreviewOptions
    from mpmlc.preview.run import serve

    sink = Sink()
    events = _timeline_options(event, events_file, max_duration, sink).events
    if sink.has_errors:
        sys.exit(_emit(Report(), sink))
    options = PreviewOptions(file, tuple(resource_dirs), events, max_duration, fps)
    _terminate_as_interrupt()
    sys.exit(serve(options, host, port, open_browser, lambda text: click.echo(text, err=True,
                                                                               nl=False)))
