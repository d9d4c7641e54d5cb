"""``python -m trackchain``: the ``trackchain`` command."""

import sys

from trackchain.cli import main

sys.exit(main())
