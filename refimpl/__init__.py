"""refimpl — the reference implementation of the Extended Co-RL-POMDP.

The public API, by section of the paper:

- §II-A, Eq. (1): :class:`POMDP`, :func:`absolute_transition_pomdp`, :func:`is_absolute`, :func:`predict`,
  :func:`belief_update`
- §II-B, Eq. (2): :class:`QNetwork`, :class:`Adam`, :class:`TrainingConfig`, :func:`train`
- §II-C, Eq. (3): :func:`consensus_step`, :func:`average_consensus`, :func:`novelty_biased_consensus`
- §III-A, Eqs. (4)–(7): :func:`num_subenvironments`, :func:`partition_states`, :func:`asrp_action`
- §III-B, Eqs. (8)–(10): :func:`agent_counts`, :func:`distribution_matrix`, :func:`counts_from_matrix`
- §III-C, Eqs. (11)–(12): :func:`record_end`, :func:`mission_complete`, :func:`coordinated_action`
- §IV: :class:`FireSearch`, :class:`MissionOptions`, :class:`Mission`, :func:`run_mission`,
  :func:`replay_mission`, :class:`QPolicy`, :class:`Greedy` (BM), :func:`evaluate`, :func:`wilson_interval`
"""

from . import _startup  # noqa: F401  (first: a signal while the command starts is one line, A-262)
from .baselines import Greedy
from .completion import coordinated_action, mission_complete, record_end
from .consensus import average_consensus, consensus_step, novelty_biased_consensus
from .distribution import agent_counts, counts_from_matrix, distribution_matrix
from .evaluation import Evaluation, evaluate, wilson_interval
from .firesearch import FireSearch
from .learning import train
from .mission import Mission, replay_mission, run_mission
from .options import MissionOptions
from .policies import DecisionRule, PolicyError, QPolicy
from .pomdp import POMDP, absolute_transition_pomdp, belief_update, is_absolute, predict
from .qnet import Adam, QNetwork
from .records import MissionRecord
from .subenvironments import asrp_action, num_subenvironments, partition_states
from .training_config import TrainingConfig

__version__ = "0.1.0"

__all__ = [
    "POMDP",
    "Adam",
    "DecisionRule",
    "Evaluation",
    "FireSearch",
    "Greedy",
    "Mission",
    "MissionOptions",
    "MissionRecord",
    "PolicyError",
    "QNetwork",
    "QPolicy",
    "TrainingConfig",
    "absolute_transition_pomdp",
    "agent_counts",
    "asrp_action",
    "average_consensus",
    "belief_update",
    "consensus_step",
    "coordinated_action",
    "counts_from_matrix",
    "distribution_matrix",
    "evaluate",
    "is_absolute",
    "mission_complete",
    "novelty_biased_consensus",
    "num_subenvironments",
    "partition_states",
    "predict",
    "record_end",
    "replay_mission",
    "run_mission",
    "train",
    "wilson_interval",
]
