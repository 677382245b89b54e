"""Ctrl-C held back across calls that numba cannot interrupt safely.

numba's conversion of a ``np.random.Generator`` argument for a jitted function (``unbox`` of
``NumPyRandomBitGeneratorType``, numba 0.65) calls ``ctypes.cast``, a Python function, and reads
``.value`` from its result without a NULL check. Python runs a pending signal's handler when that function
starts; if the handler raises (Ctrl-C's ``KeyboardInterrupt``), ``cast`` returns NULL and the process dies
of SIGSEGV in ``PyObject_GetAttrString(NULL, "value")``. The GA's mutation (:mod:`cceea.loop.operators`) makes
such a call every generation, so about one Ctrl-C in a few hundred, at a random moment of training, crashed
the parent of a run instead of stopping it. :func:`sigint_deferred` keeps the handler from raising inside
such a call and raises once the call has returned.

The library's bug alone (SIGSEGV at the second call; a KeyboardInterrupt raised there would be the fix)::

    import ctypes, numpy as np
    from numba import njit

    draw = njit(lambda rng: rng.random())
    rng = np.random.default_rng(0)
    draw(rng)
    def cast(obj, typ): raise KeyboardInterrupt  # what the SIGINT handler raises when it runs in cast
    ctypes.cast = cast
    draw(rng)
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["sigint_deferred"]


@contextmanager
def sigint_deferred() -> Iterator[None]:
    """Run the block with SIGINT's Python handler replaced by one that only records the signal; at the end
    the original handler gets the first recorded signal (so Ctrl-C raises ``KeyboardInterrupt`` there).

    A no-op off the main thread (Python runs signal handlers only there, so nothing can raise inside
    another thread's block) and when SIGINT has no Python handler (ignored, as in evaluation workers).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):
        yield
        return
    caught: list[tuple[int, FrameType | None]] = []
    signal.signal(signal.SIGINT, lambda signum, frame: caught.append((signum, frame)))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            previous(*caught[0])
