"""Online learners on numpy vectors: the contract, the registry and the learners.

Importing this package registers the built-in learners.
"""

from learners.base import REQUIRED_STATS, Learner, check_box, check_vector, missing_contract
from learners.registry import make_learner, register, registered, resolve

__all__ = [
    "REQUIRED_STATS",
    "Learner",
    "check_box",
    "check_vector",
    "make_learner",
    "missing_contract",
    "register",
    "registered",
    "resolve",
]
