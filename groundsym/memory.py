"""The spatial memory: one Gaussian mixture per class and kind (paper Section III-A, eq. 1–4).

Every class keeps two mixtures: *support* (``pickup`` and ``putdown`` observations:
where objects rest) and *seen* (``seen`` observations). Adding an observation updates
only the mixture of its class and kind, in this order:

1. **Aging** (eq. 2): every existing component's weight is multiplied by γ.
2. **Pruning** (eq. 3): components whose weight is now below W_prune are removed.
3. The observation is added as a component of weight 1 (its mean and covariance).
4. **Merging** (eq. 4): while some pair has Mahalanobis distance
   d = √((μᵢ−μⱼ)ᵀ(Σᵢ+Σⱼ)⁻¹(μᵢ−μⱼ)) < D_min, the closest such pair (ties: lowest index)
   is replaced by its moment-preserving merge (Williams & Maybeck) in the lower slot.

Each component remembers the observations it absorbed (ids, with weights aged like
the component), so a cluster can tell which classes and objects it holds.

*Stops in transit* (:meth:`SpatialMemory.transit`): a putdown of an object whose next
support observation is its pickup in the same run of a task (consecutive observations
with one task label) — the shopping unpacked on the counter on its way to the fridge,
an object set aside to clear the way — is a stop, not a rest. Both observations are
kept in the mixtures like any other; :meth:`SpatialMemory.resting_share` says how much
of a component is such stops, for rules that ask where a class is *kept*. Queries
(Section III-A.3) combine spatial generalization (:func:`groundsym.reduction.reduce_mixture`)
with ontological generalization (:class:`groundsym.ontology.Ontology`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np

from groundsym.errors import InputError, SettingsError, UnknownNameError
from groundsym.gaussian import Cluster
from groundsym.mixture import KINDS, ComponentBuffer, Mixture
from groundsym.observation import Observation
from groundsym.ontology import Ontology
from groundsym.reduction import check_stop, reduce_mixture, to_sym6

#: γ: a kitchen object is handled tens of times a day, its places change over weeks.
DEFAULT_GAMMA: Final = 0.99
#: W_prune: an observation never confirmed is forgotten after ~460 more of its class.
DEFAULT_PRUNE_BELOW: Final = 0.01
#: D_min: repeated placements at one spot merge; spots 10 cm apart stay apart.
DEFAULT_MERGE_BELOW: Final = 2.0


class MemorySettingsError(SettingsError):
    """A spatial memory setting (γ, W_prune, D_min) is out of range."""


@dataclass(frozen=True, slots=True)
class MemorySettings:
    """The update parameters of a spatial memory, fixed when the memory is created.

    ``gamma`` (γ, 0 < γ ≤ 1) is the aging factor applied to a mixture's components each
    time its class gets an observation of that kind. The default 0.99 gives an observation
    a half-life of about 69 later observations of its class: in a kitchen, where a cup or
    the milk is handled tens of times a day but the places they go (fridge, table,
    cupboard) stay the same for weeks, that is days of use, so the memory follows a
    rearranged kitchen within a week and is not swayed by one odd placement. A place in
    regular use keeps a weight up to 1/(1−γ) = 100.

    ``prune_below`` (W_prune ≥ 0) removes components whose aged weight drops below it.
    The default 0.01 forgets a single never-confirmed observation after
    log(0.01)/log(0.99) ≈ 458 later observations of its class, which bounds the size of
    the mixture of a class in steady use.

    ``merge_below`` (D_min ≥ 0, the Mahalanobis distance of two components, not squared)
    merges components closer than it. For two observations of the same spot, d² follows
    χ²(3), so the default 2.0 merges about three in four repeated placements at one spot,
    while two spots 10 cm apart seen with 2 cm localization noise (d ≈ 3.5) stay
    separate components — generalising to places is left to the queries.

    ``MemorySettings(1, 0, 0)`` keeps every observation as its own component.
    """

    gamma: float = DEFAULT_GAMMA
    prune_below: float = DEFAULT_PRUNE_BELOW
    merge_below: float = DEFAULT_MERGE_BELOW

    def __post_init__(self) -> None:
        for name in ("gamma", "prune_below", "merge_below"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise MemorySettingsError(f"{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise MemorySettingsError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0.0 < self.gamma <= 1.0:
            raise MemorySettingsError(f"gamma must be in (0, 1] (1 = no aging), got {self.gamma!r}")
        if self.prune_below < 0.0:
            raise MemorySettingsError(
                f"prune_below must be ≥ 0 (0 = never prune), got {self.prune_below!r}"
            )
        if self.merge_below < 0.0:
            raise MemorySettingsError(
                f"merge_below must be ≥ 0 (0 = never merge), got {self.merge_below!r}"
            )


def check_kind(kind: str) -> str:
    """Return kind if it is "support" or "seen"; raise UnknownNameError otherwise."""
    if kind not in KINDS:
        raise UnknownNameError("mixture kind", kind, KINDS)
    return kind


class SpatialMemory:
    """Per-class support and seen mixtures, updated by each observation (eq. 1–4)."""

    def __init__(self, settings: MemorySettings | None = None) -> None:
        self.settings = MemorySettings() if settings is None else settings
        self._buffers: dict[tuple[str, str], ComponentBuffer] = {}
        self._objects: list[str] = []
        self._enclosed: list[bool | None] = []
        self._latest: dict[str, Observation] = {}
        # Stops in transit: the task run of each observation, each object's last support
        # observation (id, action, run), and the ids found to be stops.
        self._run = 0
        self._task: str | None = None
        self._last_support: dict[str, tuple[int, str, int]] = {}
        self._transit: set[int] = set()

    @classmethod
    def restore(
        cls,
        settings: MemorySettings,
        buffers: dict[tuple[str, str], ComponentBuffer],
        objects: list[str],
        latest: dict[str, Observation],
        enclosed: list[bool | None] | None = None,
        steps: Sequence[tuple[str, str | None]] | None = None,
    ) -> SpatialMemory:
        """Return a memory holding exactly this state ((kind, label) → buffer; ids 1..n).

        ``enclosed`` holds each observation's containment (default: none known);
        ``steps`` each observation's (action, task), from which the stops in transit are
        found again (default: none known, so none is a stop).
        """
        memory = cls(settings)
        memory._buffers = dict(buffers)
        memory._objects = list(objects)
        memory._enclosed = list(enclosed) if enclosed is not None else [None] * len(objects)
        if len(memory._enclosed) != len(memory._objects):
            raise ValueError(
                f"expected the containment of {len(objects)} observations, "
                f"got {len(memory._enclosed)}"
            )
        memory._latest = dict(latest)
        if steps is not None:
            if len(steps) != len(memory._objects):
                raise ValueError(
                    f"expected the action and task of {len(objects)} observations, got {len(steps)}"
                )
            for obs_id, (action, task) in enumerate(steps, start=1):
                memory._follow(obs_id, memory._objects[obs_id - 1], action, task)
        return memory

    def copy(self) -> SpatialMemory:
        """Return an independent copy of this memory."""
        memory = SpatialMemory.restore(
            self.settings,
            {key: b.copy() for key, b in self._buffers.items()},
            self._objects,
            self._latest,
            self._enclosed,
        )
        memory._run, memory._task = self._run, self._task
        memory._last_support = dict(self._last_support)
        memory._transit = set(self._transit)
        return memory

    def add(self, observation: Observation) -> int:
        """Add one observation (age, prune, add, merge) and return its id (1, 2, ...)."""
        if not isinstance(observation, Observation):
            raise InputError(f"expected an Observation, got {type(observation).__name__}")
        kind = "support" if observation.is_support else "seen"
        key = (kind, observation.label)
        buffer = self._buffers.get(key)
        if buffer is None:
            buffer = self._buffers[key] = ComponentBuffer()
        self._objects.append(observation.object)
        self._enclosed.append(observation.enclosed)
        obs_id = len(self._objects)
        s = self.settings
        buffer.add(
            obs_id,
            observation.mean,
            to_sym6(observation.cov),
            s.gamma,
            s.prune_below,
            s.merge_below,
        )
        self._latest[observation.object] = observation
        self._follow(obs_id, observation.object, observation.action, observation.task)
        return obs_id

    def _follow(self, obs_id: int, name: str, action: str, task: str | None) -> None:
        """Track task runs and mark a putdown and the pickup after it in one run as a stop."""
        if obs_id > 1 and task != self._task:
            self._run += 1
        self._task = task
        if action not in ("pickup", "putdown"):
            return
        before = self._last_support.get(name)
        if (
            action == "pickup"
            and before is not None
            and before[1] == "putdown"
            and before[2] == self._run
            and task is not None
        ):
            self._transit.update((before[0], obs_id))
        self._last_support[name] = (obs_id, action, self._run)

    def transit(self) -> frozenset[int]:
        """Return the ids of the support observations that are stops in transit.

        A stop is a putdown and the pickup of the same object that is its next support
        observation, in the same run of a task (module doc). Observations without a task
        are never stops.
        """
        return frozenset(self._transit)

    def resting_share(self, sources: Mapping[int, float]) -> float:
        """Return the share of a component's source weight {id: weight} not in transit (0–1)."""
        total = sum(sources.values())
        if total <= 0:
            return 1.0
        return sum(w for i, w in sources.items() if i not in self._transit) / total

    def add_many(self, observations: Iterable[Observation]) -> int:
        """Add observations in order and return how many were added."""
        count = 0
        for observation in observations:
            self.add(observation)
            count += 1
        return count

    def observation_count(self) -> int:
        """Return the number of observations ever added."""
        return len(self._objects)

    def object_of(self, observation_id: int) -> str:
        """Return the object (instance) name of the observation with this id."""
        if not 1 <= observation_id <= len(self._objects):
            raise UnknownNameError("observation id", str(observation_id), ())
        return self._objects[observation_id - 1]

    def containment(self, sources: Mapping[int, float]) -> tuple[float, float]:
        """Return (enclosed weight, known weight) of a component's sources {id: weight}."""
        enclosed = known = 0.0
        for obs_id, weight in sources.items():
            flag = self._enclosed[obs_id - 1]
            if flag is not None:
                known += weight
                if flag:
                    enclosed += weight
        return enclosed, known

    def classes(self, kind: str = "support") -> tuple[str, ...]:
        """Return the sorted labels that have a mixture of this kind ("support" or "seen")."""
        check_kind(kind)
        return tuple(sorted(label for k, label in self._buffers if k == kind))

    def mixture(self, label: str, kind: str = "support") -> Mixture:
        """Return the mixture of a class and kind (empty if the class was never observed)."""
        check_kind(kind)
        buffer = self._buffers.get((kind, label))
        if buffer is None:
            known = {lab for _, lab in self._buffers}
            if label not in known:
                raise UnknownNameError("class", label, known)
            buffer = ComponentBuffer()
        return buffer.snapshot(label, kind)

    def buffers(self) -> dict[tuple[str, str], ComponentBuffer]:
        """Return the live buffers by (kind, label) (for the store; do not modify)."""
        return self._buffers

    def latest_observations(self) -> dict[str, Observation]:
        """Return each object's most recently added observation, of any action."""
        return dict(self._latest)

    def object_weights(self, label: str, kind: str = "support") -> list[dict[str, float]]:
        """Return, per component of a mixture, the object names it holds with their weights."""
        result = []
        for source in self.mixture(label, kind).sources:
            names: dict[str, float] = {}
            for obs_id, weight in source.items():
                name = self._objects[obs_id - 1]
                names[name] = names.get(name, 0.0) + weight
            result.append(names)
        return result

    def resolve(
        self,
        classes: Sequence[str] | None,
        kind: str = "support",
        ontology: Ontology | None = None,
    ) -> tuple[str, ...]:
        """Return the labels a query for classes reads (None = all; nodes = their subtrees)."""
        present = self.classes(kind)
        if classes is None:
            return present
        if isinstance(classes, str):
            classes = [classes]
        tree = Ontology.default() if ontology is None else ontology
        known = {label for _, label in self._buffers}
        wanted: set[str] = set()
        for cls in classes:
            if cls not in known and cls not in tree:
                raise UnknownNameError("class", cls, known | set(tree.classes()))
            wanted.update(tree.expand(cls))
        return tuple(label for label in present if label in wanted)

    def query(
        self,
        classes: Sequence[str] | None = None,
        method: str = "runnalls",
        clusters: int | None = None,
        max_deviation: float | None = None,
        kind: str = "support",
        ontology: Ontology | None = None,
        level_gap: float | None = None,
    ) -> list[Cluster]:
        """Return the clusters of a spatial + ontological generalization query.

        ``classes`` None reads every class of the kind; a class that is a node of the
        ontology (default: the shipped kitchen ontology) reads itself and all its
        descendants. The components of those mixtures are reduced together by ``method``
        down to ``clusters`` or with deviation ≤ ``max_deviation`` metres, and cut into
        support levels ``level_gap`` metres apart (see :mod:`groundsym.reduction`).
        Returns [] when the classes have no components.
        """
        check_stop(method, clusters, max_deviation)
        labels = self.resolve(classes, kind, ontology)
        mixtures = [self.mixture(label, kind) for label in labels]
        mixtures = [m for m in mixtures if len(m)]
        if not mixtures:
            return []
        weights = np.concatenate([m.weights for m in mixtures])
        means = np.concatenate([m.means for m in mixtures])
        covs = np.concatenate([m.covs for m in mixtures])
        members = [member for m in mixtures for member in m.members()]
        containment = [self.containment(source) for m in mixtures for source in m.sources]
        return reduce_mixture(
            weights,
            means,
            covs,
            method,
            clusters=clusters,
            max_deviation=max_deviation,
            members=members,
            level_gap=level_gap,
            containment=containment,
        )


def replay(observations: Iterable[Observation], settings: MemorySettings) -> SpatialMemory:
    """Return a new memory built by adding the observations in order."""
    memory = SpatialMemory(settings)
    memory.add_many(observations)
    return memory
