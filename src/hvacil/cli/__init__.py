"""The ``hvacil`` command line: the parser (``parser``), one thin function per subcommand (``commands``) and the
entry with the error contract (``main``)."""

from .main import main
from .parser import build_parser

__all__ = ["build_parser", "main"]
