"""The ``mjcrowd`` command: a thin shell over the library.

``parser`` builds the options from the request model
(``mjcrowd.evaluation.request``), ``commands`` holds one handler per
sub-command, and ``main`` turns refusals into one ``mjcrowd: error:`` line
and Ctrl-C into one line and exit status 130.
"""

from __future__ import annotations

import sys

from mjcrowd.cli.app import main
from mjcrowd.cli.parser import build_parser

__all__ = ["build_parser", "main"]

if __name__ == "__main__":
    sys.exit(main())
