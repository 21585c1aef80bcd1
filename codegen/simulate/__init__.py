"""MuJoCo rollouts of a plan (docs/simulation.md).

A scene file becomes a headless MuJoCo model in the x-z plane (the scene's y
is MuJoCo's z; angles are counter-clockwise seen from -y, so every hinge has
axis (0, -1, 0)):

- the object: one body with slide x, slide z and a hinge, its mass and its
  inertia about the centre of mass from the scene; its collision shape is the
  box spanned by its points (every object point a contact uses must be a
  corner of that box, so the corner touches exactly);
- environment points: capsules across the plane of radius `radius`, centred
  `radius` off the point along the outward normal of the edge they touch at
  the plan's start pose, so that the start pose is exactly the touching pose;
  environment edges: planes;
- each arm: a planar chain of bodies (link mass and inertia from the
  settings, gravity compensated like a real arm's controller does), each
  joint driven by a position servo with a velocity reference,
  force = kp (q_ref - q) + kv (q_ref_dot - q_dot), clipped to the force limit
  (MuJoCo `position` actuators with kv; the control is q_ref + kv/kp q_ref_dot),
  commands held for one control period (zero-order hold).  The arm's contact
  points are capsules on its last link, offset like the environment's;
- one explicit contact pair per scene contact, friction mu = tan(friction
  angle) from the scene's parameters (never the planner's reduced angle),
  with the settings' solref/solimp; no other collisions.

Not supported (ValueError naming it): an object without a rectangular point
set, a contact between an object point that is not a corner and an edge,
edges of an arm, object points touching object edges, a path parameter that
is not an object coordinate.

The core API is data-only: `rollout(scene, plan, params, ...)` takes the
scene (codegen.scene.scene.load's result or a file), the parameter values of the
physical scene (a dict of every parameter; the scene's defaults where
missing) and the plan as numpy arrays at a control period, and returns a
`Rollout` with s(t), every contact's gap, slip and force, the final state and
the verdict against `Criteria`.

The package's modules, by job: settings (engine and servo settings, the neighbourhood),
geometry (the scene's numbers, the bodies' frames), rigid (the rigid model's contact forces),
compliance (the soft contacts' depths, the deflection-aware commands), model (the MuJoCo
model), sensing (what the controller measures: Measurement), controller (the control laws:
Measurement in, Command out), record (the rollout's records of the true world), rollout,
judge (Criteria and the verdict), world (World: how the simulated world differs from
the model), plans (plan_case, resampling), retime (the push's start
around the rest), cli (contactgen simulate).

May import: contactgen.api, contactgen.derive, contactgen.scene, contactgen.errors,
contactgen.budget, contactgen.resources and its own modules; nothing of emit or cli.
"""

from .settings import Settings, neighbourhood, label
from .geometry import Geometry, _values, _num, _rot, _perp, _body_frame, _contact_normal, _point_world, _arm_tip
from .rigid import rigid_sdd_interval, rigid_contact_forces, _rigid_columns
from .compliance import (
    contact_depth,
    deflected_pose,
    deflected_commands,
    _impedance,
    _sliding_motion,
    _smooth,
    _normal_forces,
)
from .model import Model, build_model
from .sensing import Measurement, Sensor
from .controller import Controller, tracking_controller, Command, ControlLaw, OpenLoop, PhaseLaw, make_law
from .ctrack import CTrack, CLaw
from .sweepjob import rollout_job
from .judge import Criteria, judge
from .world import World, robot_contacts, dimension_params, face_direction
from .rollout import Rollout, rollout, sweep
from .plans import PlanArrays, plan_case, resample_knots, bounds_violation
from .retime import soft_brake, ramped_push
from .cli import main, _number, _load_plan_file

__all__ = [
    "Settings",
    "neighbourhood",
    "label",
    "Geometry",
    "rigid_sdd_interval",
    "rigid_contact_forces",
    "contact_depth",
    "deflected_pose",
    "deflected_commands",
    "Model",
    "build_model",
    "Measurement",
    "Sensor",
    "Controller",
    "tracking_controller",
    "CTrack",
    "CLaw",
    "rollout_job",
    "Command",
    "ControlLaw",
    "OpenLoop",
    "PhaseLaw",
    "make_law",
    "Criteria",
    "judge",
    "Rollout",
    "rollout",
    "sweep",
    "PlanArrays",
    "plan_case",
    "resample_knots",
    "bounds_violation",
    "soft_brake",
    "ramped_push",
    "main",
    "World",
]
