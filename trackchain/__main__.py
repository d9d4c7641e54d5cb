"""``python -m trackchain``: the ``trackchain`` command."""

import sys

from trackchain.app.cli import main

sys.exit(main())
