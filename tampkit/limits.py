"""Moved to `tampkit.core.limits`; `tampkit.limits` stays a name for it (the same module object)."""

import sys

from tampkit.core import limits as _moved

sys.modules[__name__] = _moved
