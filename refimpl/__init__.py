"""refimpl — reference implementation of the Extended Co-RL-POMDP."""

__version__ = "0.1.0"
