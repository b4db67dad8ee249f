"""``python -m granwall`` is the ``granwall`` command."""

from .cli import main

main()
