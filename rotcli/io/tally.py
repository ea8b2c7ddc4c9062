"""The warnings and notices of one file's chunks, reported in file order.

Conventions
-----------
- A warned row (``ChunkOut.warn_lines``): the first :data:`~rotcli.io.records.WARN_LIMIT`
  are reported one by one (``warning: pts.csv:17: <reason>``), then, after the last
  chunk, one summary line per reason (``warning: pts.csv: <reason> on N rows in total``).
- A notice (``ChunkOut.notices``) is reported once per file and reason, after the last
  chunk: ``warning: pts.csv:17: <reason> (N rows, this the first)``.
- A chunk's own events (skipped rows) and its warnings are reported together, by line.

Used by the engine (:mod:`rotcli.io.engine`) and the cluster's blocks
(:mod:`rotcli.io.blocks`), so that both report a file the same way.
"""

from __future__ import annotations

from rotcli.io.records import WARN_LIMIT

__all__ = ["ReportTally"]


class ReportTally:
    """Counts a file's warnings and notices chunk by chunk (chunks in file order).

    Examples
    --------
    >>> t = ReportTally("p.csv")
    >>> t.chunk_messages([(3, "skipped: p.csv:3: bad")], [(2, "far")], [("odd", 2, 1)])
    ['warning: p.csv:2: far', 'skipped: p.csv:3: bad']
    >>> t.final_messages(), t.warned
    (['warning: p.csv:2: odd (1 row, this the first)'], 1)
    """

    def __init__(self, name: str):
        self.name = name
        self.warned = 0
        self._counts: dict[str, int] = {}            # reason -> warned rows
        self._notices: dict[str, list[int]] = {}     # reason -> [first line, count]

    def chunk_messages(self, events, warn_lines, notices) -> list[str]:
        """The messages of one chunk to report now, by line: its ``events`` ``(line,
        message)`` and the warned rows ``(line, reason)`` within the limit; its
        ``notices`` ``(reason, first line, count)`` are kept for :meth:`final_messages`."""
        events = list(events)
        for ln, reason in warn_lines:
            if self.warned < WARN_LIMIT:
                events.append((ln, f"warning: {self.name}:{ln}: {reason}"))
            self.warned += 1
            self._counts[reason] = self._counts.get(reason, 0) + 1
        for reason, first, count in notices:
            self._notices.setdefault(reason, [first, 0])[1] += count
        events.sort(key=lambda e: e[0])
        return [msg for _, msg in events]

    def final_messages(self) -> list[str]:
        """After the last chunk: the per-reason summaries (past the limit) and the notices."""
        out = []
        if self.warned > WARN_LIMIT:
            out += [f"warning: {self.name}: {reason} on {count} rows in total"
                    for reason, count in self._counts.items()]
        out += [f"warning: {self.name}:{first}: {reason} "
                f"({count} row{'s' if count != 1 else ''}, this the first)"
                for reason, (first, count) in self._notices.items()]
        return out
