"""
navground plugin: the FriWalk controllers as navground behaviours, navground as a peer.

Optional: nothing else in friwalk_socnav imports this package, and the planner and the
simulator never need navground. Importing it registers three navground behaviours (the
`navground_behaviors` entry point in setup.py points here, so `navground.core.load_plugins()`
and every navground experiment YAML see them):

- ``friwalk_proposed``: opinion dynamics choose the side, ovals make the path (Algorithm 1);
- ``friwalk_opinion``: the opinion-dynamics-only baseline (the paper's Table I);
- ``friwalk_ovals``: the oval-limit-cycles-only baseline (the paper's Table I).

`driver.NavgroundController` goes the other way: a navground behaviour (ORCA, HL, HRVO,
SocialForce) with the core controller interface, so `core.simulation.simulate` can drive the
robot with it among the core's human models (see `evaluate peers`).
"""
from .behaviors import (BEHAVIOR_NAMES, FriWalkOpinion, FriWalkOvals,  # noqa: F401
                        FriWalkProposed)
