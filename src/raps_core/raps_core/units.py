"""Unit conversions used across the packages (SI inside every model; kWh only where people read)."""
from __future__ import annotations

from typing import Final

J_PER_KWH: Final = 3.6e6
