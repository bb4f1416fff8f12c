"""Shared fixtures of the executive's tests: the kitchen domain, its signature, a planner."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from executive.planning import Planner
from executive.signature import KitchenSignature, kitchen_signature
from groundsym.pddl import Domain, load_domain

#: The shipped kitchen domain.
KITCHEN = Path(__file__).parents[2] / "domains" / "kitchen.pddl"


@pytest.fixture(scope="session")
def kitchen_domain() -> Domain:
    """The shipped kitchen domain."""
    return load_domain(KITCHEN)


@pytest.fixture(scope="session")
def signature(kitchen_domain: Domain) -> KitchenSignature:
    """The kitchen domain's predicate and type names."""
    return kitchen_signature(kitchen_domain)


@pytest.fixture(scope="module")
def planner() -> Iterator[Planner]:
    """Fast Downward, kept warm for a module's tests."""
    with Planner(backend="direct", timeout=20.0) as p:
        yield p
