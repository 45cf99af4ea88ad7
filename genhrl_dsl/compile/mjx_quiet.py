"""`mujoco.mjx`, imported without its stdout noise.

mujoco-mjx 3.17 prints "Failed to import warp" to stdout when its optional Warp backend is not
installed, which would corrupt genhrlc's JSON and SARIF output. Every module of the back end
imports mjx from here.
"""

import contextlib
import io

with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx  # noqa: E402

__all__ = ["mjx"]
