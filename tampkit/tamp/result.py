"""Moved to `tampkit.core.plan`; `tampkit.tamp.result` stays a name for it (the same module object)."""

import sys

from tampkit.core import plan as _moved

sys.modules[__name__] = _moved
