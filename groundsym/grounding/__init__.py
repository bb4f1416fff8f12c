"""Grounding: name the clusters of support locations with common sense (paper Section IV).

Two models give P(symbol | cluster). The default, the evidence model
(:mod:`~groundsym.grounding.evidence`), combines what a cluster holds, whether the robot
had to open a door or a drawer to reach it, its height and what stands over it; it joins
the clusters that make one place and binds by a claim rule that leaves a cluster unnamed
rather than guess. The paper's linear opinion pool over each cluster's members
(:mod:`~groundsym.grounding.pool`) with an optimal one-to-one assignment
(:mod:`~groundsym.grounding.assignment`, :mod:`~groundsym.grounding.binding`) is
``model="pool"``. A teacher confirms the uncertain and unnamed ones
(:mod:`~groundsym.grounding.teacher`).
"""

from groundsym.grounding.answers import carry_answers
from groundsym.grounding.assignment import (
    BIND_THRESHOLD,
    CLAIM_PROBABILITY,
    CONFIRM_MARGIN,
    FILL_PROBABILITY,
)
from groundsym.grounding.binding import GroundingError, bind, bind_matrix, uncertain
from groundsym.grounding.describe import describe_table
from groundsym.grounding.edits import add_location, rebind, suggest_names
from groundsym.grounding.evidence import DEFAULT_MODEL, MODELS, EvidenceSettings
from groundsym.grounding.pool import DEFAULT_FUNCTION, kb_functions, kb_rows
from groundsym.grounding.query import LEVEL_GAP, MAX_DEVIATION, ground, query_clusters

__all__ = [
    "BIND_THRESHOLD",
    "CLAIM_PROBABILITY",
    "CONFIRM_MARGIN",
    "DEFAULT_FUNCTION",
    "DEFAULT_MODEL",
    "FILL_PROBABILITY",
    "LEVEL_GAP",
    "MAX_DEVIATION",
    "MODELS",
    "EvidenceSettings",
    "GroundingError",
    "add_location",
    "bind",
    "bind_matrix",
    "carry_answers",
    "describe_table",
    "ground",
    "kb_functions",
    "kb_rows",
    "query_clusters",
    "rebind",
    "suggest_names",
    "uncertain",
]
