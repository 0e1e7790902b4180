"""``python -m hvacil.cli``: the ``hvacil`` command."""

import sys

from .main import main

sys.exit(main())
