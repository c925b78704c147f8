"""Planners: the paper's rectilinear strategies (and, later, the curvilinear ones)."""

from .rectilinear import RectilinearResult as RectilinearResult
from .rectilinear import RectilinearStatus as RectilinearStatus
from .rectilinear import best_crossing as best_crossing
from .rectilinear import best_offset as best_offset
from .rectilinear import best_ray as best_ray
