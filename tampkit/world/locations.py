"""Placement generators: how the regions of a scene become the PDDL location objects (a plugin kind).

A generator turns each region into named `Location`s; the discretisation adds them to the PDDL
problem and puts each movable body at its nearest one. Two ship, registered through the same
`tampkit_register_locations` hook as any plugin's:

* `grid`: the region cut at `resolution` into `<region>_<i>_<j>` (offsets in steps from the centre);
* `sampled`: `count` seeded random points per region, `<region>_s<k>`, each with one location per
  yaw in `yaws` (`<region>_s<k>_y<j>` when there are several): the body is put down turned to
  that yaw about the vertical.

A scene selects one with a `locations:` section (`{generator: sampled, count: 12}`); the command
line overrides it with `locations=NAME` and `locations.NAME.KEY=VALUE`.
"""

from __future__ import annotations

import hashlib
import math
import random
from dataclasses import dataclass, field
from typing import Any, Callable, List, Mapping, Sequence

from tampkit.core.errors import InputError, brief


@dataclass(frozen=True)
class Location:
    """A place in a region where a body can be put down; yaw (radians) turns the body, None keeps it."""

    name: str
    region: str
    index: tuple[int, ...]
    position: tuple[float, float, float]   # on the support's top surface
    yaw: float | None = None


@dataclass(frozen=True)
class LocationContext:
    """What a generator receives: one region, the run's resolution and seed, and its settings."""

    region: Any                    # tampkit.world.scene.RegionSpec
    resolution: float
    seed: int
    settings: Any                  # an instance of the generator's settings dataclass


@dataclass(frozen=True)
class LocationsSpec:
    """A registered placement generator: generate(context) -> the region's locations, in a stable order."""

    name: str
    generate: Callable[[LocationContext], Sequence[Location]] | str   # or "module:attr", imported on first use
    description: str = ""
    defaults: Mapping[str, Any] = field(default_factory=dict)   # deprecated: a mapping made into settings=
    settings_help: Mapping[str, str] = field(default_factory=dict)   # with defaults=: setting -> one line (docs)
    # how many locations generate(context) would make, without making them (refuses huge inputs
    # before their memory is spent; None: counted as they are made)
    count: Callable[[LocationContext], float] | None = None
    settings: type | None = None      # its settings dataclass (tampkit.core.settings); None: no settings

    def __post_init__(self) -> None:
        from tampkit.core.settings import defaults_of, settings_class

        cls = settings_class(self.name, self.settings, self.defaults, "placement generator")
        object.__setattr__(self, "settings", cls)
        object.__setattr__(self, "defaults", defaults_of(cls))   # read-only view: the dataclass's defaults


def grid_locations(ctx: LocationContext) -> list[Location]:
    """Grid points of a region: (2*floor(L/2/s)+1) per side, centred on the region."""
    region, s = ctx.region, ctx.resolution
    nx = int(math.floor(region.half_extents[0] / s + 1e-9))
    ny = int(math.floor(region.half_extents[1] / s + 1e-9))
    cx, cy, cz = region.center
    return [Location(f"{region.name}_{i}_{j}", region.name, (i, j), (cx + i * s, cy + j * s, cz))
            for i in range(-nx, nx + 1) for j in range(-ny, ny + 1)]


def grid_count(ctx: LocationContext) -> float:
    """The number of grid points grid_locations makes (a float: inf for absurd resolutions)."""
    hx, hy = ctx.region.half_extents[0], ctx.region.half_extents[1]
    per_side = [2 * math.floor(h / ctx.resolution + 1e-9) + 1 if math.isfinite(h / ctx.resolution) else math.inf
                for h in (hx, hy)]
    return float(per_side[0]) * float(per_side[1])


def _stable_seed(*parts: object) -> int:
    # hash() of a str changes between processes; same seed must give the same locations everywhere
    return int.from_bytes(hashlib.sha256(repr(parts).encode()).digest()[:8], "little")


@dataclass
class SampledSettings:
    """The sampled generator's settings (locations.sampled.KEY)."""

    count: int = 12                 # placements sampled per region (seeded by the run's seed and the region's name)
    yaws: List[float] = field(default_factory=lambda: [0.0])   # degrees about the vertical: one location per
                                                               # placement and yaw (several: the body is turned to each)
    margin: float = 0.0             # metres kept free inside the region's edges

    def __post_init__(self) -> None:
        if self.count < 1:
            raise InputError(f"expected a positive integer, got {self.count!r}", source="count")
        if not self.yaws:
            raise InputError("expected a non-empty list of angles in degrees, got []", source="yaws")
        # a yaw of inf or NaN is no heading: a body put down there would get a NaN orientation
        bad = next((k for k, y in enumerate(self.yaws) if not _finite(y)), None)
        if bad is not None:
            raise InputError(f"yaws[{bad}]: expected a finite angle in degrees, got {brief(self.yaws[bad])}",
                             source="yaws")
        if not _finite(self.margin) or self.margin < 0:
            raise InputError(f"expected a non-negative number of metres, got {self.margin!r}", source="margin")


def sampled_locations(ctx: LocationContext) -> list[Location]:
    """count seeded uniform points per region (margin metres inside its edges), one location per yaw."""
    s: SampledSettings = ctx.settings
    count, margin = int(s.count), float(s.margin)
    yaws = [math.radians(float(y)) for y in s.yaws]
    region = ctx.region
    hx, hy = region.half_extents[0] - margin, region.half_extents[1] - margin
    if hx < 0 or hy < 0:
        raise InputError(f"margin {margin} m is wider than region {region.name!r}", source="locations.sampled.margin")
    rng = random.Random(_stable_seed("sampled", ctx.seed, region.name))
    cx, cy, cz = region.center
    out = []
    for k in range(count):
        x, y = cx + rng.uniform(-hx, hx), cy + rng.uniform(-hy, hy)
        for j, yaw in enumerate(yaws):
            name = f"{region.name}_s{k}" + (f"_y{j}" if len(yaws) > 1 else "")
            out.append(Location(name, region.name, (k, j), (x, y, cz), yaw if len(yaws) > 1 or yaw else None))
    return out


def _finite(value: float) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:         # an integer too big for a float (10**400)
        return False


def _sampled_count(ctx: LocationContext) -> float:
    return float(ctx.settings.count) * len(ctx.settings.yaws)


GRID = LocationsSpec("grid", grid_locations, "regions cut into a grid at `resolution` metres: <region>_<i>_<j>",
                     count=grid_count)
SAMPLED = LocationsSpec("sampled", sampled_locations,
                        "count seeded random placements per region, each at every yaw in yaws (degrees): "
                        "<region>_s<k>[_y<j>]; resolution is not used",
                        count=_sampled_count, settings=SampledSettings)
SPECS = [GRID, SAMPLED]
