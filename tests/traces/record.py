"""Re-record every trace in ``data/`` (only on purpose, with a CHANGELOG entry; see ``tracing.py``).

``python tests/traces/record.py NAME ...`` records only the cases named (a new env's first traces).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from tracing import CASES, dump, path, record  # noqa: E402

if __name__ == "__main__":
    only = set(sys.argv[1:])
    for name, env_id, config, seeds in CASES:
        if only and name not in only:
            continue
        for seed in seeds:
            t = record(env_id, config, seed)
            dump(t, path(name, seed))
            print(f"{path(name, seed).name}: {t['steps']} steps")
