"""``python -m wristdyn.carrier``: the arms mount() knows (``--arms``), the checker's verdicts (``--verdicts``)."""

from .arms import main

raise SystemExit(main())
