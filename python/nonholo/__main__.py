"""``python -m nonholo``: the command line of :mod:`nonholo.cli`."""

from nonholo.cli import main

raise SystemExit(main())
