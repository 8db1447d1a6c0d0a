"""``python -m uav_coop_cli``: the same as the ``uav-coop`` command."""

from uav_coop_cli.main import main

raise SystemExit(main())
