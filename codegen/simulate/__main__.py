"""python -m contactgen.simulate: the command line of contactgen simulate (cli.py)."""

import sys

from .cli import main

sys.exit(main())
