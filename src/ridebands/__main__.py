"""``python -m ridebands``: the same as the ``ridebands`` command."""

from .cli import main

raise SystemExit(main())
