"""``python -m sph.study schema``: print the pipeline config schema."""
from .config import main

raise SystemExit(main())
