"""When a published zone applies: permanent, between two date-times, and on a weekly schedule,
all evaluated in UTC.

An :class:`Applicability` is a union of :class:`Period` s (ED-269 ``applicability[]``, ED-318
``limitedApplicability[]``, a KML ``TimeSpan``); an empty one is permanent.  A period runs from
``start`` to ``end`` (either may be open) and, when it has :class:`Slot` s, only on their days
between their times of day.  A slot whose end is not after its start runs past midnight into the
next day.  Date-times must carry a time zone; times of day are UTC (ED-269 writes them
``hh:mm:ss.ssZ``; one written without a zone is read as UTC, one with an offset is converted).
Sunrise/sunset events (ED-318 ``startEvent``/``endEvent``: SR, SS, BMCT, EECT) are not computed:
such a slot counts as the whole day, which keeps the zone (the safe side) and is said in the
import report.

Examples
--------
>>> from datetime import datetime, timezone
>>> weekend_evenings = Applicability((Period(slots=(Slot.parse(["SAT", "SUN"], "17:00Z",
...                                                             "23:00Z"),)),))
>>> sat = datetime(2026, 6, 20, 18, 0, tzinfo=timezone.utc)          # a Saturday
>>> weekend_evenings.active_at(sat), weekend_evenings.active_at(sat.replace(hour=12))
(True, False)
>>> [(a.hour, b.hour) for a, b in weekend_evenings.intervals(sat.replace(hour=12),
...                                                          sat.replace(hour=20))]
[(17, 20)]
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import date, datetime, time, timedelta, timezone
from typing import Any

from ..errors import RiskoptTypeError, ValidationError

__all__ = ["DAYS", "Slot", "Period", "Applicability", "parse_datetime", "parse_time_of_day",
           "as_when"]

#: ED-269 day names, Monday first (``datetime.weekday()`` order); ``ANY`` is every day
DAYS = ("MON", "TUE", "WED", "THU", "FRI", "SAT", "SUN")
_DAY = timedelta(days=1)
_TIME = re.compile(r"^(\d{1,2}):(\d{2})(?::(\d{2})(?:\.(\d+))?)?\s*(Z|[+-]\d{2}:?\d{2})?$")


def parse_datetime(value: Any, field: str) -> datetime:
    """An aware UTC datetime from ISO 8601 text (``Z`` or an offset required) or a datetime.

    Examples
    --------
    >>> parse_datetime("2026-06-20T18:00:00+02:00", "startDateTime").isoformat()
    '2026-06-20T16:00:00+00:00'
    >>> parse_datetime("2026-06-20T18:00:00", "startDateTime")
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: startDateTime must be a date-time with a time zone (e.g. 2026-06-20T18:00:00Z), got '2026-06-20T18:00:00'
    """
    if isinstance(value, datetime):
        out = value
    elif isinstance(value, str):
        text = value.strip()
        if text[-1:] in ("Z", "z"):
            text = text[:-1] + "+00:00"
        try:
            out = datetime.fromisoformat(text)
        except ValueError:
            raise ValidationError(field, "must be an ISO 8601 date-time with a time zone (e.g. "
                                  "2026-06-20T18:00:00Z)", value) from None
    else:
        raise RiskoptTypeError(f"{field} must be an ISO 8601 date-time text, got {value!r}")
    if out.tzinfo is None or out.utcoffset() is None:
        raise ValidationError(field, "must be a date-time with a time zone (e.g. "
                              "2026-06-20T18:00:00Z)", value)
    return out.astimezone(timezone.utc)


def parse_time_of_day(value: Any, field: str) -> float:
    """Seconds after midnight UTC of ``hh:mm[:ss[.ss]][Z|±hh:mm]`` (no zone: UTC; ``24:00``
    is the end of the day).

    Examples
    --------
    >>> parse_time_of_day("17:30:00.00Z", "startTime"), parse_time_of_day("19:00+02:00", "t")
    (63000.0, 61200.0)
    >>> parse_time_of_day("25:00", "endTime")
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: endTime must be a time of day hh:mm[:ss][Z] (UTC), got '25:00'
    """
    m = _TIME.match(value.strip()) if isinstance(value, str) else None
    if m is None:
        raise ValidationError(field, "must be a time of day hh:mm[:ss][Z] (UTC)", value)
    h, mi, s = int(m.group(1)), int(m.group(2)), int(m.group(3) or 0)
    frac = float("0." + m.group(4)) if m.group(4) else 0.0
    if h > 24 or mi > 59 or s > 59 or (h == 24 and (mi or s or frac)):
        raise ValidationError(field, "must be a time of day hh:mm[:ss][Z] (UTC)", value)
    secs = h * 3600.0 + mi * 60.0 + s + frac
    zone = m.group(5)
    if zone and zone != "Z":
        sign = -1 if zone[0] == "-" else 1
        digits = zone[1:].replace(":", "")
        secs -= sign * (int(digits[:2]) * 3600 + int(digits[2:]) * 60)
        secs %= 86400.0
    return secs


@dataclass(frozen=True)
class Slot:
    """Days of the week (0 = Monday) and a UTC time-of-day window, seconds after midnight.

    ``end <= start`` runs past midnight; ``event`` marks a slot given by sunrise/sunset events
    (counted as the whole day).
    """

    days: frozenset[int]
    start: float = 0.0
    end: float = 86400.0
    event: bool = False

    @classmethod
    def parse(cls, days: Any, start: Any = None, end: Any = None, *, field: str = "schedule",
              event: bool = False) -> Slot:
        """From ED-269 day names (``MON``..``SUN``, ``ANY``; a name or a list) and times."""
        if isinstance(days, str):
            days = [days]
        if days is None:
            days = ["ANY"]
        if not isinstance(days, (list, tuple)) or not days:
            raise ValidationError(f"{field}.day", "must be a list of MON..SUN or ANY", days)
        out: set[int] = set()
        for j, d in enumerate(days):
            key = str(d).strip().upper()[:3] if isinstance(d, str) else d
            if key == "ANY":
                out.update(range(7))
            elif key in DAYS:
                out.add(DAYS.index(key))
            else:
                raise ValidationError(f"{field}.day[{j}]", "must be one of " + ", ".join(DAYS)
                                      + " or ANY", d)
        s = 0.0 if start is None or event else parse_time_of_day(start, f"{field}.startTime")
        e = 86400.0 if end is None or event else parse_time_of_day(end, f"{field}.endTime")
        if s == e == 0.0:
            e = 86400.0
        return cls(frozenset(out), s, e, event)

    def intervals(self, t0: datetime, t1: datetime) -> list[tuple[datetime, datetime]]:
        """The slot's windows that overlap ``[t0, t1)``, clipped to it."""
        out = []
        day = datetime.combine(t0.date() - _DAY, time(0), tzinfo=timezone.utc)
        last = datetime.combine(t1.date(), time(0), tzinfo=timezone.utc)
        while day <= last:
            if day.weekday() in self.days:
                a = day + timedelta(seconds=self.start)
                b = day + timedelta(seconds=self.end)
                if self.end <= self.start:
                    b += _DAY
                a, b = max(a, t0), min(b, t1)
                if a < b:
                    out.append((a, b))
            day += _DAY
        return out


@dataclass(frozen=True)
class Period:
    """From ``start`` to ``end`` (aware UTC datetimes; None: open), on ``slots`` if any."""

    start: datetime | None = None
    end: datetime | None = None
    slots: tuple[Slot, ...] = ()

    def intervals(self, t0: datetime, t1: datetime) -> list[tuple[datetime, datetime]]:
        a = t0 if self.start is None else max(t0, self.start)
        b = t1 if self.end is None else min(t1, self.end)
        if not a < b:
            return []
        if not self.slots:
            return [(a, b)]
        return [w for s in self.slots for w in s.intervals(a, b)]

    @property
    def uses_events(self) -> bool:
        return any(s.event for s in self.slots)


#: the widest window that stands for "any time" when a period is evaluated at an instant
_FAR_PAST = datetime(1900, 1, 1, tzinfo=timezone.utc)
_FAR_FUTURE = datetime(2200, 1, 1, tzinfo=timezone.utc)


@dataclass(frozen=True)
class Applicability:
    """A union of periods (none: permanent)."""

    periods: tuple[Period, ...] = ()

    @property
    def permanent(self) -> bool:
        return not self.periods

    @property
    def uses_events(self) -> bool:
        """True when some slot is given by sunrise/sunset events (counted as whole days)."""
        return any(p.uses_events for p in self.periods)

    def intervals(self, t0: datetime, t1: datetime) -> list[tuple[datetime, datetime]]:
        """The sorted, merged windows within ``[t0, t1)`` in which the zone applies."""
        if self.permanent:
            return [(t0, t1)] if t0 < t1 else []
        raw = sorted(w for p in self.periods for w in p.intervals(t0, t1))
        merged: list[tuple[datetime, datetime]] = []
        for a, b in raw:
            if merged and a <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], b))
            else:
                merged.append((a, b))
        return merged

    def active_at(self, t: datetime) -> bool:
        """Whether the zone applies at the instant ``t`` (aware)."""
        return bool(self.intervals(t, t + timedelta(microseconds=1)))

    def describe(self) -> str:
        """A short text: ``permanent`` or the periods and slots."""
        if self.permanent:
            return "permanent"
        parts = []
        for p in self.periods:
            when = []
            if p.start is not None or p.end is not None:
                a = "…" if p.start is None else p.start.strftime("%Y-%m-%dT%H:%MZ")
                b = "…" if p.end is None else p.end.strftime("%Y-%m-%dT%H:%MZ")
                when.append(f"{a}–{b}")
            for s in p.slots:
                days = ",".join(DAYS[d] for d in sorted(s.days)) if len(s.days) < 7 else "ANY"
                hours = "events (whole day)" if s.event else (
                    f"{_hhmm(s.start)}–{_hhmm(s.end)}Z")
                when.append(f"{days} {hours}")
            parts.append(" ".join(when) or "always")
        return "; ".join(parts)


def _hhmm(secs: float) -> str:
    return f"{int(secs // 3600):02d}:{int(secs % 3600 // 60):02d}"


def as_when(at: Any, field: str = "at") -> tuple[datetime, datetime] | None:
    """``at`` as a window ``(t0, t1)`` of aware UTC datetimes (an instant gives ``t0 == t1``).

    Accepts a datetime or ISO 8601 text (an instant), a pair of them (a window), or None.

    Examples
    --------
    >>> t0, t1 = as_when("2026-06-20T18:00Z")
    >>> t0 == t1, t0.isoformat()
    (True, '2026-06-20T18:00:00+00:00')
    >>> as_when(("2026-06-20T19:00Z", "2026-06-20T18:00Z"))
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: at must be a window (start, end) with start before end, got ...
    """
    if at is None:
        return None
    if isinstance(at, (str, datetime)):
        t = parse_datetime(at, field)
        return t, t
    if isinstance(at, date):
        raise RiskoptTypeError(f"{field} must be a date-time with a time zone, not a date: {at!r}")
    try:
        a, b = at
    except (TypeError, ValueError):
        raise RiskoptTypeError(f"{field} must be a datetime, ISO 8601 text, or a (start, end) "
                               f"window of them, got {at!r}") from None
    t0, t1 = parse_datetime(a, f"{field}[0]"), parse_datetime(b, f"{field}[1]")
    if not t0 < t1:
        raise ValidationError(field, "must be a window (start, end) with start before end",
                              (str(a), str(b)))
    return t0, t1
