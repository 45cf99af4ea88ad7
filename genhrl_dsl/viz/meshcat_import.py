"""Importing meshcat, lazily and quietly.

meshcat 0.3.2 (its newest release) imports its server module on `import meshcat`, and that
imports `zmq.eventloop.ioloop`, which pyzmq >= 17 marks deprecated with a DeprecationWarning;
with warnings as errors (the test suite, `python -W error`) the import itself would fail. The
warning is about meshcat's code, not ours, so exactly that one is silenced, only while
importing. Nothing else in the viewer imports meshcat directly.
"""

from __future__ import annotations

import warnings
from types import ModuleType

ZMQ_IOLOOP_DEPRECATION = r"zmq\.eventloop\.ioloop is deprecated"


def import_meshcat() -> ModuleType:
    """The `meshcat` package, with `geometry`, `commands`, `animation`, `path` and
    `servers.zmqserver` loaded."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=ZMQ_IOLOOP_DEPRECATION, category=DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver  # noqa: F401  (loaded by meshcat's __init__ too; named for clarity)
    return meshcat
