"""Files: atomic writes (a reader sees the old file or the new one, never half of one), canonical JSON, digests.

>>> import tempfile
>>> from pathlib import Path
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = Path(tmp) / "runs" / "summary.json"  # missing folders are made
...     write_json_atomic(path, {"seed": 3, "mean_delay_s": 12.5})
...     print(path.read_text(), end="")
...     print([p.name for p in path.parent.iterdir()])  # no temporary file left beside it
...     print(len(sha256_file(path)))
{
  "seed": 3,
  "mean_delay_s": 12.5
}
['summary.json']
64
>>> canonical_json({"seed": 3, "mean_delay_s": 12.5})  # one spelling: sorted keys, no spaces
'{"mean_delay_s":12.5,"seed":3}'
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any


def canonical_json(data: Any) -> str:
    """Return ``data`` as compact JSON with sorted keys: one spelling per value (hashes, log lines, keys)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, synced and renamed over it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with tmp.open("wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(path)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    write_bytes_atomic(path, text.encode())


def write_json_atomic(path: str | Path, data: Any) -> None:
    """Write ``data`` to ``path`` as indented JSON (numpy scalars as floats), atomically."""
    write_text_atomic(path, json.dumps(data, indent=2, default=float) + "\n")


def sha256_file(path: str | Path) -> str:
    """Return the SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with Path(path).open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
