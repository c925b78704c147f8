"""Planners: the paper's rectilinear strategies and the curvilinear ones (Algorithm 2,
boundary following, the shortest zero-risk path)."""

from .curvilinear import BugMode as BugMode
from .curvilinear import CurvilinearResult as CurvilinearResult
from .curvilinear import CurvilinearStatus as CurvilinearStatus
from .curvilinear import Detour as Detour
from .curvilinear import Turn as Turn
from .curvilinear import bug_path as bug_path
from .curvilinear import safest_path as safest_path
from .curvilinear import safest_tradeoff as safest_tradeoff
from .rectilinear import RectilinearResult as RectilinearResult
from .rectilinear import RectilinearStatus as RectilinearStatus
from .rectilinear import best_crossing as best_crossing
from .rectilinear import best_offset as best_offset
from .rectilinear import best_ray as best_ray
