"""The one exception for messages meant for the user.

Readers and writers raise ``SplineMotionError`` with a sentence that says what is
wrong and how to fix it; operators catch it (and only it) and show it with
``self.report``. A core ``ValueError`` on user data is converted where the blender
layer calls core; any other exception is a bug and shows as a traceback. It is a
``ValueError`` so that callers of the writer that expect one keep working.
"""

from __future__ import annotations


class SplineMotionError(ValueError):
    """A user-facing error: ``str(error)`` is the message to show."""
