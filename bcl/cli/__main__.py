"""`python -m bcl.cli`: the same as the `bcl` command."""
import sys

from .main import main

sys.exit(main())
