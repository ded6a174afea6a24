"""The results log: one JSON line per finished episode, appended as episodes finish.

An interrupted evaluation loses nothing that finished: each record is written, flushed and
synced before the next one starts, and a run started again skips every key already logged.
A last line cut short by a kill is dropped (and cut off the file) on loading; any other
unreadable line is an error naming the file and line, never silently skipped.

>>> import tempfile
>>> from pathlib import Path
>>> with tempfile.TemporaryDirectory() as tmp:
...     log = ResultsLog(Path(tmp) / "episodes.jsonl")
...     log.append({"key": "give-way|roundabout|light|0", "status": "ok"})
...     log.append({"key": "give-way|roundabout|light|1", "status": "ok"})
...     with log.path.open("a") as f:
...         _ = f.write('{"key": "give-way|roun')  # a record cut short by a kill
...     print(sorted(log.load()))
...     print(len(log.path.read_text().splitlines()), "lines left: the cut one is gone")
['give-way|roundabout|light|0', 'give-way|roundabout|light|1']
2 lines left: the cut one is gone
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from evcorridor.files import canonical_json


class ResultsLogError(ValueError):
    """A results log is corrupt beyond a cut-off last line; the message names the file and line."""


class ResultsLog:
    """A JSONL file of episode records keyed by ``record["key"]``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def load(self) -> dict[str, dict[str, Any]]:
        """Return the logged records by key (the last of a repeated key wins); cut off a partial last line."""
        if not self.path.exists():
            return {}
        raw = self.path.read_bytes()
        complete, _, partial = raw.rpartition(b"\n")
        records: dict[str, dict[str, Any]] = {}
        for number, line in enumerate(complete.split(b"\n") if complete else [], start=1):
            try:
                record = json.loads(line)
                if not isinstance(record, dict) or "key" not in record:
                    raise ValueError("not a record with a 'key'")
            except ValueError as exc:
                raise ResultsLogError(f"{self.path}: line {number} is not a valid record ({exc})") from exc
            records[record["key"]] = record
        if partial:  # written up to a kill: dropped, so that episode runs again
            with self.path.open("r+b") as f:
                f.truncate(len(raw) - len(partial))
        return records

    def append(self, record: dict[str, Any]) -> None:
        """Append ``record`` as one line, flushed and synced before returning."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = canonical_json(record) + "\n"
        with self.path.open("a") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())
