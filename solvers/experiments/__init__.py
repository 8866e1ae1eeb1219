"""Closed-loop experiments for any model: protocols, simulation, campaigns, figures, the CLI.

A :class:`Scenario` supplies model, :class:`Plant`, walls, safety distance and
its default controllers; a :class:`Controller` (usually a
:class:`MaxMinController`: an :class:`Estimator` and a planner) turns
measurements into inputs. :func:`simulate` runs one seed, :func:`run_campaign`
many (resumable, on a process pool or a Dask cluster). Names come from
:func:`register_controller` and :func:`register_scenario`.
"""

from ._campaign import run_campaign as run_campaign
from ._campaign import summarize as summarize
from ._check import DimensionMismatch as DimensionMismatch
from ._check import check_scenario as check_scenario
from ._closed_loop import simulate as simulate
from ._controllers import CONTROLLERS as CONTROLLERS
from ._controllers import MaxMinController as MaxMinController
from ._controllers import UnknownNameError as UnknownNameError
from ._controllers import controller_names as controller_names
from ._controllers import make_controller as make_controller
from ._controllers import register_controller as register_controller
from ._estimators import EKFEstimator as EKFEstimator
from ._estimators import SetFilterEstimator as SetFilterEstimator
from ._estimators import as_estimator as as_estimator
from ._log import ClosedLoopLog as ClosedLoopLog
from ._metrics import METRIC_NAMES as METRIC_NAMES
from ._metrics import METRIC_UNITS as METRIC_UNITS
from ._metrics import run_metrics as run_metrics
from ._plots import plot_closed_loop as plot_closed_loop
from ._presets import CampaignScenario as CampaignScenario
from ._presets import load_scenario as load_scenario
from ._presets import register_scenario as register_scenario
from ._presets import scenario_names as scenario_names
from ._protocols import Controller as Controller
from ._protocols import Estimator as Estimator
from ._protocols import Plant as Plant
from ._protocols import Scenario as Scenario
from ._result import CampaignResult as CampaignResult
from ._runs_csv import RUN_COLUMNS as RUN_COLUMNS
from ._runs_csv import read_runs as read_runs
from ._settings import ClosedLoopSettings as ClosedLoopSettings
from ._tables import runs_table as runs_table
from ._tables import summary_table as summary_table
