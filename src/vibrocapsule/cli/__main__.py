"""``python -m vibrocapsule.cli``: the same as the ``vibrocapsule`` console script."""

from . import main

raise SystemExit(main())
