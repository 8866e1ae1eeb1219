"""Planners that maximise a PlanningProblem's cumulative max–min reward.

:class:`DiscreteMaxMinPlanner` searches a discrete input set level by level
(batched, branch and bound, equal to exhaustive enumeration);
:class:`ContinuousPlanner` solves a CasADi NLP with IPOPT over box-bounded inputs.
Both return a :class:`Plan`.
"""

from ._continuous import ContinuousPlanner as ContinuousPlanner
from ._discrete import DiscreteMaxMinPlanner as DiscreteMaxMinPlanner
from ._discrete import Plan as Plan
from ._discrete import PlanningError as PlanningError
