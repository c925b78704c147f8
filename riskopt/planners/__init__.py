"""Planners: the paper's rectilinear strategies and the curvilinear ones (Algorithm 2,
boundary following, the shortest zero-risk path), and the one strategy dispatch.

Layout: :mod:`.rectilinear` (package: kernels, shadows, families, branch_bound, result);
:mod:`.curvilinear` (overview and re-exports) over :mod:`.curvilinear_result`, :mod:`.bug`,
:mod:`.safest`, :mod:`.certificate`, :mod:`.graph`, :mod:`.disks`, :mod:`.circles`;
:mod:`.dispatch` (strategy name -> geometric path).  The dispatch is not imported here (import
``riskopt.planners.dispatch``).
"""

from .bug import bug_path as bug_path
from .curvilinear_result import BugMode as BugMode
from .curvilinear_result import CurvilinearResult as CurvilinearResult
from .curvilinear_result import CurvilinearStatus as CurvilinearStatus
from .curvilinear_result import Detour as Detour
from .curvilinear_result import Turn as Turn
from .rectilinear import RectilinearResult as RectilinearResult
from .rectilinear import RectilinearStatus as RectilinearStatus
from .rectilinear import best_crossing as best_crossing
from .rectilinear import best_offset as best_offset
from .rectilinear import best_ray as best_ray
from .safest import safest_path as safest_path
from .safest import safest_tradeoff as safest_tradeoff
