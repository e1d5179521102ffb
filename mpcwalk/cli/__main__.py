"""``python -m mpcwalk.cli``: the same as the ``mpcwalk`` command."""

import sys

from . import main

sys.exit(main())
