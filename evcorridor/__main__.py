"""``python -m evcorridor``: the command line, as the ``evcorridor`` script runs it."""

from evcorridor.cli import app

if __name__ == "__main__":
    app(prog_name="evcorridor")
