"""Fixtures of the apps tests: the command line run in-process."""

from __future__ import annotations

from dataclasses import dataclass

import pytest


@dataclass
class CliResult:
    """Exit code and what ``safecobot ARGS...`` printed on stdout and stderr."""

    code: int
    out: str
    err: str

    @property
    def output(self) -> str:
        """stdout and stderr together, line breaks folded (messages are checked, not their wrapping)."""
        return " ".join((self.out + "\n" + self.err).split())


@pytest.fixture
def cli(capsys):
    """``cli("run", "idle-cell", "--seed", "-1")`` runs ``safecobot run idle-cell --seed -1`` in this
    process (safecobot.apps.cli.main) and returns a :class:`CliResult`."""
    from safecobot.apps.cli import main

    def run(*argv: str) -> CliResult:
        capsys.readouterr()
        code = main([str(a) for a in argv])
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return run
