"""A worker process of the local-processes backend: ``python -m evcorridor.evaluation.worker R W``.

It reads ``(task, time_limit_s)`` pairs from file descriptor R and writes one record per task
to W (pickled, as :mod:`multiprocessing.connection` frames them), after first writing "ready"
once its imports are done; ``None`` or the parent closing the pipe ends it.

:func:`serve` is the loop; here it runs in a thread of this process, on two pipes:

>>> import json, threading
>>> from multiprocessing import Pipe
>>> from evcorridor.evaluation.tasks import EpisodeTask
>>> from_worker, to_parent = Pipe(duplex=False)
>>> from_parent, to_worker = Pipe(duplex=False)
>>> thread = threading.Thread(target=serve, args=(from_parent, to_parent))
>>> thread.start()
>>> from_worker.recv()
'ready'
>>> to_worker.send((EpisodeTask("give-way", "EVCorridor/Roundabout-v3", json.dumps({"horizon_s": 60}), 0), None))
>>> from_worker.recv()["status"]
'ok'
>>> to_worker.send(None)  # done: the worker returns
>>> thread.join()
"""

from __future__ import annotations

import sys
from multiprocessing.connection import Connection

from evcorridor.evaluation.tasks import WorkerCache, run_task


def serve(inbox: Connection, outbox: Connection) -> None:
    """Run tasks from ``inbox``, sending each record to ``outbox``, until told to stop."""
    cache = WorkerCache()
    cache.warm_up()
    outbox.send("ready")
    try:
        while True:
            try:
                message = inbox.recv()
            except EOFError:  # the parent is gone
                return
            if message is None:
                return
            task, limit = message
            try:
                outbox.send(run_task(task, limit, cache))
            except (BrokenPipeError, EOFError):
                return
    finally:
        cache.close()


def main(argv: list[str]) -> None:
    """Serve on the descriptors named in ``argv`` (read, write)."""
    read_fd, write_fd = int(argv[0]), int(argv[1])
    serve(Connection(read_fd, readable=True, writable=False), Connection(write_fd, readable=False, writable=True))


if __name__ == "__main__":
    main(sys.argv[1:])
