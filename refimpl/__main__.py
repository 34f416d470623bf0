"""``python -m refimpl``: the ``refimpl`` command line (:func:`refimpl.cli.main`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
