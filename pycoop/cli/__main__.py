"""``python -m pycoop.cli``: the same as the ``pycoop`` command."""
import sys

from . import main

sys.exit(main())
