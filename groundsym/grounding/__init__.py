"""Grounding: name the clusters of support locations with common sense (paper Section IV).

A linear opinion pool over each cluster's members gives P(symbol | cluster)
(:mod:`~groundsym.grounding.pool`); an optimal assignment on that matrix binds one symbol
per cluster (:mod:`~groundsym.grounding.assignment`, :mod:`~groundsym.grounding.binding`);
a teacher confirms the uncertain bindings (:mod:`~groundsym.grounding.teacher`).
"""

from groundsym.grounding.answers import carry_answers
from groundsym.grounding.assignment import BIND_THRESHOLD, CONFIRM_MARGIN
from groundsym.grounding.binding import GroundingError, bind, bind_matrix, uncertain
from groundsym.grounding.describe import describe_table
from groundsym.grounding.edits import add_location, rebind, suggest_names
from groundsym.grounding.pool import DEFAULT_FUNCTION, kb_functions, kb_rows
from groundsym.grounding.query import LEVEL_GAP, MAX_DEVIATION, ground, query_clusters

__all__ = [
    "BIND_THRESHOLD",
    "CONFIRM_MARGIN",
    "DEFAULT_FUNCTION",
    "LEVEL_GAP",
    "MAX_DEVIATION",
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
