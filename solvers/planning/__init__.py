"""Planners that maximise a PlanningProblem's cumulative max–min reward.

:class:`DiscreteMaxMinPlanner` searches a discrete input set level by level
(batched, branch and bound, equal to exhaustive enumeration);
:class:`ContinuousPlanner` solves a CasADi NLP with IPOPT over box-bounded inputs;
:class:`MultiStagePlanner` evaluates a robust multi-stage scenario tree over branched
values of the systematic error (the do-mpc-style baseline). All return a :class:`Plan`.

The cumulative max–min reward is that of Hekler et al. [1]_, eq. 17.

References
----------
.. [1] A. Hekler, D. Lyons, B. Noack and U. D. Hanebeck, "Nonlinear model predictive
   control considering stochastic and systematic uncertainties with sets of
   densities", Proc. IEEE International Conference on Control Applications (CCA),
   2010.
"""

from ._continuous import ContinuousPlanner as ContinuousPlanner
from ._discrete import DiscreteMaxMinPlanner as DiscreteMaxMinPlanner
from ._multistage import MultiStagePlanner as MultiStagePlanner
from ._multistage import branch_values as branch_values
from ._plan import Plan as Plan
from ._plan import PlanningError as PlanningError
