"""Offline look: Panel's FAST design without its Google-Fonts stylesheet.

Panel serves every script and style of the page itself, except the FAST design's
``font`` resource (https://fonts.googleapis.com/css?family=Open+Sans), which a lab
machine without internet cannot load. The page uses the system UI font instead.
"""

from __future__ import annotations

from panel.theme.fast import Fast

SYSTEM_FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif"


def use_offline_fonts() -> None:
    """Drop the FAST design's web-font resource (idempotent; affects this server process)."""
    if "font" in Fast._resources:
        Fast._resources = {k: v for k, v in Fast._resources.items() if k != "font"}
