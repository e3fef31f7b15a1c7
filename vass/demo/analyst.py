"""The demo's second process: tracks, aligns and draws the action shot of each rendered
controller while the main process renders the next one (:class:`vass.demo.run.Analyst`).

A plain ``python -m vass.demo.analyst`` subprocess, not a :mod:`multiprocessing` one: a spawned
multiprocessing child imports the caller's main script again, which a script calling
:func:`vass.demo.run_demo` without an ``if __name__ == "__main__"`` guard would turn into
endless respawns.  Jobs and results travel as length-prefixed pickles over the child's stdin
and stdout (its own prints go to stderr); a job's exception travels back and is raised in the
caller.
"""

from __future__ import annotations

import gc
import os
import pickle
import signal
import struct
import sys
from typing import IO, Any

_LENGTH = struct.Struct("<Q")


def send(stream: IO[bytes], value: Any) -> None:
    """Write one length-prefixed pickle."""
    data = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def receive(stream: IO[bytes]) -> Any:
    """Read one length-prefixed pickle; EOFError at the end of the stream."""
    head = stream.read(_LENGTH.size)
    if len(head) < _LENGTH.size:
        raise EOFError("the stream ended")
    (size,) = _LENGTH.unpack(head)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError("the stream ended inside a message")
    return pickle.loads(data)


def main() -> None:
    """Serve jobs ``(controller outcome, calib.json, config)`` until stdin ends (the demo's
process gone, killed or not, ends this one after its current job)."""
    from vass.demo.run import _analyst_setup, analyse_in_process

    # Ctrl-C reaches the whole process group: the demo's own process stops this one (and says
    # what was kept); a traceback from here would not be a vass line
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    jobs = os.fdopen(os.dup(sys.stdin.fileno()), "rb")
    results = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    sys.stdout = sys.stderr  # a library's print must not reach the results' stream
    _analyst_setup()
    while True:
        try:
            job = receive(jobs)
        except EOFError:
            # the demo waits for this process's exit: leave the collector's sweep of every
            # object the libraries made out of it (the operating system frees the memory)
            gc.freeze()
            return
        try:
            send(results, (True, analyse_in_process(*job)))
        except Exception as exc:  # raised in the caller, as in the process that ran it
            send(results, (False, exc))


if __name__ == "__main__":
    main()
