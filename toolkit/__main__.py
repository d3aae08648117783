"""``python -m toolkit``: the ``dither`` command line."""

from toolkit.cli.commands import main

raise SystemExit(main())
