"""``python -m bulletrov`` = the ``bulletrov`` command."""

import sys

from bulletrov.cli import main

sys.exit(main())
