"""``python -m vibrocapsule``: the same as the ``vibrocapsule`` console script."""

from .cli import main

raise SystemExit(main())
