"""``python -m cpptp``: the same as the ``cpptp`` command."""

from .cli import run_command

run_command()
