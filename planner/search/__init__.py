"""The global front end of the alley dock: a Hybrid A* over the tractor-semitrailer state.

Its job is the manoeuvre's *shape* — how many legs, which way each is driven, where the cusps
are and the states along the way — from which the alley OCP
(:mod:`planner.manoeuvres.alley`) starts; the OCP refines it and the certificates decide, as
without the search. The search also gives the verdict "search exhausted" when no
collision-free path with the allowed cusps exists at its resolution (evidence, not a proof).

Layout::

    frame.py      the slot's frame (origin at the entrance centre, x out of the slot, y to
                  its left): the yard, start and end there, mirror-symmetric by construction
    motion.py     motion primitives on the shared model (vectorised over primitives)
    collision.py  clearance of both bodies by the yard's exact distances, certified between
                  samples with the bodies' point-speed bounds
    funnel.py     the analytic finish: reverse legs that end docked, integrated backwards
                  from the docked state (driving out of the stall, the trailer's stable way)
    heuristic.py  the admissible cost-to-go bound (straight line, Reeds–Shepp)
    distance_map.py  the obstacle-aware 2-D bound: Dijkstra on a conservative grid of
                  rear-axle positions, and its proof that the dock is out of reach
    astar.py      the search itself: :func:`search_alley` -> :class:`SearchResult`
"""

from planner.search.astar import SearchResult, SearchSettings, search_alley, task_distance_map
from planner.search.distance_map import DistanceMap

__all__ = ["DistanceMap", "SearchResult", "SearchSettings", "search_alley", "task_distance_map"]
