"""``pyco build``, ``pyco validate`` and ``pyco info``: the FMU export and its checks."""
from __future__ import annotations

from ..export.commands import cmd_build, cmd_info, cmd_validate

__all__ = ["cmd_build", "cmd_info", "cmd_validate"]
