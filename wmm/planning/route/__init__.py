"""A global route for the platform point P_c, planned before the run.

The potential field of Eqs. (12)-(14) is local: in a concave pocket its
forces cancel short of the goal. :class:`RoutePlanner` plans, on the obstacles
as the platform's own collision bodies see them, a collision-free route for
P_c from its start to its goal placement that keeps the clearance the field
likes where there is room; the field can then pull towards a point moving
along it (:meth:`Route.lookahead`). Where there is no way,
:class:`NoRouteError` names the obstacles that close it and the narrowest gap.

Modules: :mod:`~wmm.planning.route.footprint` (the platform's footprint, the
obstacles' cross-sections at its height), :mod:`~wmm.planning.route.search`
(the grid, the search, the FCL check, the diagnosis),
:mod:`~wmm.planning.route.result` (the route and its queries).
"""

from .footprint import (
    Footprint,
    Section,
    column_bodies,
    cross_sections,
    platform_footprint,
    signed_distance,
)
from .result import Route, RoutePoint
from .search import NoRouteError, RouteParams, RoutePlanner, plan_route

__all__ = [
    "Footprint",
    "NoRouteError",
    "Route",
    "RouteParams",
    "RoutePlanner",
    "RoutePoint",
    "Section",
    "column_bodies",
    "cross_sections",
    "plan_route",
    "platform_footprint",
    "signed_distance",
]
