"""``python -m resection.bench`` (see :mod:`resection.bench.cli`)."""

from resection.bench.cli import main

raise SystemExit(main())
