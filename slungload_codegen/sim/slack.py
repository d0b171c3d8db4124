"""Slack cables in a result: the intervals a cable was slack and the re-tightenings that ended them.

Both slack-capable plants report them alike: the MuJoCo engine (:func:`slack_intervals`, from the
tendons' lengths at every engine step) and our hybrid model (``Plant(cables="hybrid")``, from the
located events, :mod:`.hybrid`).  :func:`slack_summary` is ``summary.json``'s slack report of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..layout import CABLE_EVENTS

__all__ = ["SlackInterval", "Retightening", "slack_intervals", "slack_summary", "from_events", "DEEP_SLACK"]

_SLACK, _STICK = CABLE_EVENTS["EVENT_SLACK"], CABLE_EVENTS["EVENT_STICK"]

DEEP_SLACK = 1e-3  #: [m] a slack episode whose cable shortened by at least this is *deep*; shallower ones are counted apart


@dataclass(frozen=True)
class SlackInterval:
    """A time a cable was slack: from ``start`` to ``end`` [s], ``max_shortening`` the most the
    load-vehicle distance fell below l_i [m].  On MuJoCo the times are engine steps; on the hybrid
    model they are the located events (``end`` None: still slack when the run ended), and the
    shortening is sampled at the plant step ends and the events (an episode within one plant step
    records 0)."""

    cable: int
    start: float
    end: float | None
    max_shortening: float

    @property
    def duration(self) -> float:
        return float("nan") if self.end is None else self.end - self.start

    def as_dict(self) -> dict:
        return {"cable": self.cable, "start_s": self.start, "end_s": self.end,
                "duration_s": None if self.end is None else self.duration, "max_shortening_m": self.max_shortening}


@dataclass(frozen=True)
class Retightening:
    """Cable ``cable`` snapping taut at ``time`` [s] on the hybrid model: the impulse ``impulse``
    [N s] it took, the impulse ``other_impulse`` the other cable took with it (0 when it was slack or
    went slack: a cable pulls, so under the restitution rule it is never negative), its closing speed
    ``closing_speed`` n_i·(v_i − v) [m/s] before, and the rule applied (``"restitution"``: e as
    given; ``"stick"``: slower than the stick speed, plastic and held taut with the other)."""

    cable: int
    time: float
    impulse: float
    other_impulse: float
    closing_speed: float
    rule: str

    def as_dict(self) -> dict:
        return {"cable": self.cable, "time_s": self.time, "impulse_Ns": self.impulse,
                "other_impulse_Ns": self.other_impulse, "closing_speed_m_s": self.closing_speed, "rule": self.rule}


def slack_intervals(shortening: np.ndarray, h: float, margin: float) -> list[SlackInterval]:
    """Intervals where a cable was shorter than l_i (its limit inactive, no force), per engine step."""
    out = []
    for i in range(2):
        slack = shortening[:, i] > margin
        if not slack.any():
            continue
        edges = np.diff(np.concatenate([[0], slack.astype(np.int8), [0]]))
        for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
            out.append(SlackInterval(i + 1, round(float(a * h), 12), round(float((b - 1) * h), 12),
                                     float(shortening[a:b, i].max())))
    return sorted(out, key=lambda s: (s.start, s.cable))


def slack_summary(intervals, retightenings=None, depth: float = DEEP_SLACK) -> dict:
    """The slack report of a run's intervals (and, on the hybrid model, its re-tightenings): per cable
    how often (deep episodes, at least ``depth`` [m] of shortening, apart from shallow ones), from when
    to when, for how long in all and the worst shortening; when both cables were taut again for good;
    every interval."""
    cables = {}
    for i in (1, 2):
        mine = [s for s in intervals if s.cable == i]
        deep = [s for s in mine if s.max_shortening >= depth]
        ends = [s.end for s in mine]
        cables[f"cable{i}"] = {
            "intervals": len(mine), "deep_intervals": len(deep), "shallow_intervals": len(mine) - len(deep),
            "first_s": mine[0].start if mine else None,
            "last_s": (None if None in ends else max(ends)) if mine else None,
            "total_s": float(sum(s.duration for s in mine if s.end is not None)),
            "max_shortening_m": float(max((s.max_shortening for s in mine), default=0.0))}
    ends = [s.end for s in intervals]
    out = {"went_slack": bool(intervals), "ends_the_run": False, "deep_slack_m": depth, **cables,
           "both_taut_again_s": (None if None in ends else max(ends)) if intervals else None,
           "intervals": [s.as_dict() for s in intervals]}
    if retightenings is not None:
        out["retightenings"] = [r.as_dict() for r in retightenings]
        out["max_impulse_Ns"] = float(max((r.impulse for r in retightenings), default=0.0))
    return out


def from_events(events, open_shortening) -> tuple[list, list]:
    """``(intervals, retightenings)`` of a run's cable events ``(t, cable, kind, impulse, other_impulse,
    speed, shortening)`` (the Python plant's or the C stepper's log), with ``open_shortening[i]`` the most
    cable i had shortened in an interval still open at the end."""
    start, intervals, retightenings = {}, [], []
    for t, cable, kind, impulse, other, speed, short in events:
        cable, kind = int(cable), int(kind)
        if kind == _SLACK:
            start[cable] = float(t)
            continue
        intervals.append(SlackInterval(cable, start.pop(cable), float(t), float(short)))
        retightenings.append(Retightening(cable, float(t), float(impulse), float(other), float(speed),
                                          "stick" if kind == _STICK else "restitution"))
    for cable, t in start.items():
        intervals.append(SlackInterval(cable, t, None, float(open_shortening[cable - 1])))
    intervals.sort(key=lambda s: (s.start, s.cable))
    return intervals, retightenings

