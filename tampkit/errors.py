"""Moved to `tampkit.core.errors`; `tampkit.errors` stays a name for it (the same module object)."""

import sys

from tampkit.core import errors as _moved

sys.modules[__name__] = _moved
