import sys

from .cli.cli import run

sys.exit(run())
