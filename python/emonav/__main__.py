"""`python -m emonav …`: the same as the `emonav` command."""

import sys

from emonav.cli import main

sys.exit(main())
