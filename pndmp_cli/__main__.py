"""``python -m pndmp_cli``: the ``pndmp`` command."""
import sys

from . import main

sys.exit(main())
