"""Moved to `tampkit.core.feasibility` (with `Grasp`, `WorldState`, `Configuration` from `tampkit.core.state`
and `Failure` from `tampkit.core.failure`); `tampkit.feasibility.protocol` stays a name for it (the same
module object, which re-exports them all)."""

import sys

from tampkit.core import feasibility as _moved

sys.modules[__name__] = _moved
