"""State parameters as curves over time, and their bindings into gesture adverbs.

- Every state parameter of an animated entity is a `StateCurve`: its default until the
  first ramp, then smoothstep ramps. `setStateParameter(name, value, seconds)` at time
  `t` ramps from the curve's value at `t` (mid-ramp if another ramp is under way: the new
  one takes over from where the old one is, so the value never jumps) to `value` clamped
  to `min..max`, over `seconds` (0: a step at `t`). `bool` parameters take 0/1; `int`
  targets are rounded, the ramp between them is continuous.
- An adverb of a gesture takes, in this order: the literal argument of the call (clamped
  to the adverb's `min..max`), else a binding `polyval(mapping, state value)` clamped to
  the adverb's `min..max`, evaluated at every time it is needed (so a ramp during a
  gesture changes its style while it plays), else the adverb's default.
- Bindings of type `secondary` are not resolved here: the baker reads them from the
  entity with the curves of `EntityTrack.state`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import cached_property

import numpy as np

from mpmlc.front.model import Entity
from mpmlc.library.types import MotionData
from mpmlc.records import dataclass
from mpmlc.timeline.types import StateCurve


class StateStore:
    """The state curves of one entity while the timeline is being built (mutable)."""

    def __init__(self, entity: Entity) -> None:
        self.entity = entity
        self._ramps: dict[str, list[tuple[float, float, float, float]]] = {
            p.name: [] for p in entity.state_parameters}
        self._defaults = {p.name: float(p.default) for p in entity.state_parameters}
        # the curves are immutable: one object per curve until a ramp changes it (the
        # timeline asks for snapshots at every junction and clock chunk)
        self._curves: dict[str, StateCurve] = {}
        self._snapshot: dict[str, StateCurve] | None = None  # `curves()` until a ramp
        self._specs: dict[tuple[int, tuple[tuple[str, float], ...]],
                          tuple[MotionData, AdverbSpec]] = {}

    def adverb_spec(self, motion: MotionData, literals: Mapping[str, float]) -> AdverbSpec:
        """`adverb_spec` of this entity, once per motion and literal arguments (a
        presentation calls the same gestures again and again; a spec is immutable)."""
        key = (id(motion), tuple(literals.items()))
        hit = self._specs.get(key)
        if hit is not None and hit[0] is motion:
            return hit[1]
        spec = adverb_spec(self.entity, motion, literals)
        self._specs[key] = (motion, spec)
        return spec

    def curve(self, name: str) -> StateCurve:
        c = self._curves.get(name)
        if c is None:
            c = self._curves[name] = StateCurve(name, self._defaults[name],
                                                tuple(self._ramps[name]))
        return c

    def curves(self) -> dict[str, StateCurve]:
        """A frozen snapshot of every curve, in declaration order: one dict until a ramp
        (asked for at every junction, entry and gesture start; nobody changes it)."""
        if self._snapshot is None:
            self._snapshot = {name: self.curve(name) for name in self._ramps}
        return self._snapshot

    def value(self, name: str, t: float) -> float:
        return self.curve(name).value_at(t)

    def ramp(self, name: str, t: float, target: float, seconds: float) -> tuple[float, float]:
        """Start a ramp at `t`; returns (from, to) after clamping. Ramps come in time order."""
        param = self.entity.state_parameter(name)
        assert param is not None
        to = float(np.clip(target, param.min, param.max))
        if param.type == "bool":
            to = 1.0 if to >= 0.5 else 0.0
        elif param.type == "int":
            to = float(np.round(to))
        start = self.value(name, t)
        self._ramps[name].append((t, t + max(seconds, 0.0), start, to))
        self._curves.pop(name, None)
        self._snapshot = None
        return start, to


@dataclass(frozen=True, eq=False)
class AdverbSpec:
    """Where each adverb of one gesture request comes from.

    literal (D,): the call's values, NaN where not given; bound: (adverb index, state
    parameter, mapping coefficients) for adverbs without a literal that have a binding;
    lo/hi/default (D,) the motion's adverb ranges.
    """

    literal: np.ndarray
    bound: tuple[tuple[int, str, tuple[float, ...]], ...]
    lo: np.ndarray
    hi: np.ndarray
    default: np.ndarray

    @cached_property
    def _base(self) -> np.ndarray:
        """The values without bindings: literal, else default (once per spec)."""
        return np.where(np.isnan(self.literal), self.default, self.literal)

    def values_at(self, t: float, curves: Mapping[str, StateCurve]) -> np.ndarray:
        """`values` at one time: `(1, D)`, in Python floats (the same bits)."""
        out = self._base[None].copy()
        for d, param, mapping in self.bound:
            out[0, d] = mapped_at(mapping, curves[param].value_at(t), self._lo[d],
                                  self._hi[d])
        return out

    @cached_property
    def _lo(self) -> list[float]:
        return [float(x) for x in self.lo]

    @cached_property
    def _hi(self) -> list[float]:
        return [float(x) for x in self.hi]

    @cached_property
    def parameters(self) -> frozenset[str]:
        return frozenset(p for _, p, _ in self.bound)

    def values(self, times: np.ndarray, curves: Mapping[str, StateCurve]) -> np.ndarray:
        """Adverb values at `times (Q,)`: `(Q, D)` float64."""
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        if times.shape[0] == 1:
            return self.values_at(float(times[0]), curves)
        out = np.empty((times.shape[0], self.literal.shape[0]))
        out[:] = self._base
        for d, param, mapping in self.bound:
            x = curves[param].values(times)
            out[:, d] = mapped(mapping, x, self.lo[d], self.hi[d])
        return out


def mapped(mapping: tuple[float, ...], x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """A binding's polynomial at the state values `x (Q,)`, clamped to lo..hi. Where it
    overflows float64 (1e308 squared), the value saturates towards the sign of its
    leading term instead of becoming infinity or NaN (inf - inf) with a numpy warning.

    >>> mapped((1.0, 0.0, 0.0), np.array([2.0, 1e308, -1e308]), 0.0, 10.0).tolist()
    [4.0, 10.0, 10.0]
    >>> mapped((-1.0, 0.0, 0.0), np.array([1e308]), -5.0, 5.0).tolist()
    [-5.0]
    """
    coefficients = np.asarray(mapping, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        y = np.polyval(coefficients, x)
    bad = ~np.isfinite(y)
    if bad.any():
        nonzero = np.flatnonzero(coefficients)
        lead = coefficients[nonzero[0]] if nonzero.size else 0.0
        degree = len(coefficients) - 1 - (nonzero[0] if nonzero.size else 0)
        sign = np.sign(lead) * np.sign(x[bad]) ** degree
        y[bad] = np.where(sign >= 0, np.inf, -np.inf)
    return np.clip(y, lo, hi)


def mapped_at(mapping: tuple[float, ...], x: float, lo: float, hi: float) -> float:
    """`mapped` at one state value, in Python floats: Horner's rule as `np.polyval`
    computes it (``y = y * x + c`` from ``y = 0``), the same saturation, then `np.clip`'s
    max and min, so the same bits.

    >>> [mapped_at((1.0, 0.0, 0.0), x, 0.0, 10.0) for x in (2.0, 1e308, -1e308)]
    [4.0, 10.0, 10.0]
    """
    y = 0.0
    for c in mapping:
        y = y * x + c
    if not math.isfinite(y):
        nonzero = [i for i, c in enumerate(mapping) if c != 0.0]
        lead = mapping[nonzero[0]] if nonzero else 0.0
        degree = len(mapping) - 1 - (nonzero[0] if nonzero else 0)
        sign = _sign(lead) * _sign(x) ** degree
        y = math.inf if sign >= 0 else -math.inf
    y = y if y >= lo else lo
    return y if y <= hi else hi


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def adverb_spec(entity: Entity, motion: MotionData,
                literals: Mapping[str, float]) -> AdverbSpec:
    """The adverb sources of `motion` for a call with `literals` by adverb name."""
    names = [a.name for a in motion.decl.adverbs]
    d = len(names)
    lo = np.asarray(motion.lo, dtype=np.float64).reshape(d)
    hi = np.asarray(motion.hi, dtype=np.float64).reshape(d)
    default = np.asarray(motion.default, dtype=np.float64).reshape(d)
    literal = np.full(d, np.nan)
    for i, name in enumerate(names):
        if name in literals:
            literal[i] = float(np.clip(literals[name], lo[i], hi[i]))
    bound = []
    for param in entity.state_parameters:
        for b in param.bindings:
            if b.type == "gesture" and b.motion == motion.name and b.slot in names:
                i = names.index(b.slot)
                if np.isnan(literal[i]):
                    bound.append((i, param.name, tuple(float(c) for c in b.mapping)))
    bound.sort()
    return AdverbSpec(literal, tuple(bound), lo, hi, default)
