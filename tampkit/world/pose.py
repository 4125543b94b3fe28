"""Moved to `tampkit.core.pose`; `tampkit.world.pose` stays a name for it (the same module object)."""

import sys

from tampkit.core import pose as _moved

sys.modules[__name__] = _moved
