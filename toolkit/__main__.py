"""``python -m toolkit``: the toolkit's ``dither`` command line (every subcommand but
``report``, which the installed ``dither`` command adds from :mod:`reports.cli`)."""

from toolkit.cli import main

raise SystemExit(main())
