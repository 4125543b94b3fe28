"""Moved to `tampkit.core.geometry`; `tampkit.world.geometry` stays a name for it (the same module object)."""

import sys

from tampkit.core import geometry as _moved

sys.modules[__name__] = _moved
