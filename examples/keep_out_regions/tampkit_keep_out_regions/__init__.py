"""A placement screen: the listed bodies may not be put into the listed regions or at the listed locations."""
from tampkit.core.errors import InputError
from tampkit.core.feasibility import CheckerContext, CheckerSpec, FeasibilityQuery, FeasibilityResult
from tampkit.plugins import hookimpl


class KeepOutRegions:
    name, refines = "keep_out_regions", False             # a screen: it only prunes

    def __init__(self, context: CheckerContext):
        s = context.settings
        self.regions, self.locations, self.bodies = set(s["regions"]), set(s["locations"]), set(s["bodies"])
        known = {r.name for r in context.scene.regions}
        for region in sorted(self.regions - known):
            raise InputError(f"no region {region!r} in the scene (regions: {', '.join(sorted(known))})",
                             source="checkers.keep_out_regions.regions")

    def check(self, query: FeasibilityQuery) -> FeasibilityResult:
        out = query.kind == "place" and (not self.bodies or query.body in self.bodies) and (
            query.region in self.regions or query.location in self.locations)
        # no culprits: no body that moves could let this place in, wherever the others stand
        return FeasibilityResult(not out, self.name, probability=0.0 if out else 1.0,
                                 reason=f"{query.body} is kept out of {query.location} ({query.region})" if out else "")

    def close(self) -> None:
        pass


SPEC = CheckerSpec("keep_out_regions", KeepOutRegions, refines=False,
                   defaults={"regions": [], "locations": [], "bodies": []},   # bodies []: every body
                   description="example: no place of the listed bodies into the listed regions or locations")


@hookimpl
def tampkit_register_checkers():
    return [SPEC]
