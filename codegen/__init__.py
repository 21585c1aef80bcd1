"""contactgen: symbolic code generator for dynamic contact manipulation controllers.

The chain follows Srinivasa, Erdmann and Mason, "Control Synthesis for Dynamic
Contact Manipulation": scene -> contact kinematics (G_c, J_c) -> friction cones
(F) -> contact acceleration cone A and its face normals F_A -> phase terms
(u1, u2, u3) -> s'' bounds -> C.

The package by job, each subpackage's docstring saying what it owns and what it may import
(tests/test_layout.py enforces it): contactgen.scene (the scene file and its validation) <-
contactgen.derive (the derivation) <- contactgen.emit (the C) <- contactgen.api (the Python API
and its build cache) <- contactgen.simulate (MuJoCo rollouts) <- contactgen.cli (the command line).

Leaves: contactgen.errors, contactgen.resources, contactgen.budget and this module's own names
(__version__) may be imported by every subpackage. May import: the leaves import only each other;
this module imports the API lazily (contactgen.build, ...: contactgen.api).
"""

__version__ = "0.1.0"

_API = (
    "build",
    "load",
    "Scene",
    "Plan",
    "StatusError",
    "CompileError",
    "ContactgenError",
    "CacheError",
    "OutputError",
    "PaperModeWarning",
)
_TRACK = ("Tracker", "TrackConfig", "TrackResult", "TrackRun")  # the tracking controller (codegen/api/track.py)


def __getattr__(name):
    if name == "SceneError":  # a mistake in a scene file: names the file and the key
        from .errors import SceneError

        return SceneError
    if name == "PlanFileError":  # a plan file that cannot be read or does not fit the scene
        from .api.planfile import PlanFileError

        return PlanFileError
    # contactgen.build and friends (codegen/api/api.py), imported on first use so that
    # the command line does not load NumPy and cffi
    if name == "ActPolicy":  # the tracker's response policy (codegen/api/act.py)
        from .api import act

        return act.ActPolicy
    if name in _TRACK:
        from .api import track

        return getattr(track, name)
    if name in _API:
        from .api import api

        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
