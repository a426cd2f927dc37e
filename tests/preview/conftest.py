"""Preview fixtures; the helpers are in preview_support.py (a name no other folder uses)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
