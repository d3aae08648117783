"""``python -m toolkit``: the ``dither`` command line."""

from toolkit.cli import main

raise SystemExit(main())
