"""``python -m certify``: the ``certify`` command."""

import sys

from certify.cli import main

sys.exit(main())
