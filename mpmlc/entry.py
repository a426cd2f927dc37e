"""The `mpmlc` process: the command line, then a quick exit.

A run ends by tearing its interpreter down (every module, every object), 20 to 40 ms
for a simulate: time spent after the work is done. Like mypy's `hard_exit`, the process
flushes its output and leaves with `os._exit` once the command has finished, but only
when nothing waits for the normal exit: no atexit callback (a temporary folder's
cleanup, a worker pool), no thread but the main one. Otherwise, and for anything but
an exit status, it exits as usual. In-process callers (the tests' click runner) call
`mpmlc.cli.main` and never come here.

The cyclic garbage collector runs less often in this process (like mypy's build): the
timeline's objects live until the run ends, and with the default threshold (a young
collection every 700 allocations) a 10-minute `simulate` spent 14 ms of its 0.7 s
traversing them; every collection still happens, 70 times less often.
"""

from __future__ import annotations

import atexit
import gc
import os
import sys
import threading
from typing import NoReturn

GC_YOUNG_THRESHOLD = 50_000  # allocations between young collections (Python's: 700)


def run() -> NoReturn:
    gc.set_threshold(GC_YOUNG_THRESHOLD, *gc.get_threshold()[1:])
    from mpmlc.cli import main

    try:
        main()
    except SystemExit as done:
        code = done.code
        if (code is None or type(code) is int) and _nothing_waits():
            try:
                for stream in (sys.stdout, sys.stderr):
                    if stream is not None:
                        stream.flush()
            except (OSError, ValueError):  # a closed pipe: Python reports it as usual
                raise done from None
            os._exit(code or 0)
        raise
    sys.exit(0)  # main() always exits; a caller that stubs it still gets a status


def _nothing_waits() -> bool:
    return atexit._ncallbacks() == 0 and threading.active_count() == 1
