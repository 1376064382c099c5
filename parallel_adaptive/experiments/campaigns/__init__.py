"""Robustness campaigns: Monte-Carlo over parameter errors, noise and faults.

:func:`run_campaign` draws ``runs`` true robots around a nominal parameter set,
runs every controller on each (with the same measurement noise), records one CSV
row per run as it finishes, and ends with a Markdown report and figures. Runs go
to a local process pool by default, or to any ``concurrent.futures.Executor`` or a
Dask cluster; the same seed gives the same rows, bit for bit, on all of them.
See docs/campaigns.md.
"""

from .draws import FaultSpec, Perturbation, Range, parse_noise
from .errors import CampaignFolderError, CampaignSpecError, ExecutorError, RobotChangedError
from .identity import robot_identity
from .report import write_report
from .run import CampaignResult, run_campaign
from .runner import draw_run, run_one, run_seed, simulate_run
from .spec import CampaignSpec, ControllerSpec, make_spec
from .store import read_campaign

__all__ = [
    "CampaignFolderError",
    "CampaignResult",
    "CampaignSpec",
    "CampaignSpecError",
    "ControllerSpec",
    "ExecutorError",
    "FaultSpec",
    "Perturbation",
    "Range",
    "RobotChangedError",
    "draw_run",
    "make_spec",
    "parse_noise",
    "read_campaign",
    "robot_identity",
    "run_campaign",
    "run_one",
    "run_seed",
    "simulate_run",
    "write_report",
]
