"""``python -m addon.blender <command> ...``: the background bake CLI with the bpy module.

Registers the add-on in this Python process, runs the same entry that
``blender -b -c spline_motion <command> ...`` runs (see ``cli.py``), and unregisters
before exiting (bpy 4.2 crashes at interpreter exit while Python operators are
registered).
"""

from __future__ import annotations

import sys

from . import register, unregister
from .cli import main

if __name__ == "__main__":
    register()
    try:
        code = main(sys.argv[1:])
    finally:
        unregister()
    sys.exit(code)
