"""``python -m imageform``: the command line (:func:`imageform.cli.main`)."""

import sys

try:
    from .cli import run
except KeyboardInterrupt:  # Ctrl-C while the command is still being imported
    print("imageform: interrupted", file=sys.stderr)
    raise SystemExit(130) from None

run()
