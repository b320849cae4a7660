"""``python -m fgw_service`` is ``fgw-service``."""

from fgw_service.cli import main

raise SystemExit(main())
