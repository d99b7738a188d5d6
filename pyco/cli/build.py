"""``pyco build``, ``pyco validate`` and ``pyco info``: the FMU export and its checks.

The defaults come from :mod:`pyco.paths`: in a checkout (editable install),
``pyco build`` reads ``modelica/`` and rewrites ``fmus/`` of that checkout and
``pyco validate`` checks them; installed, ``pyco validate`` checks the FMUs
shipped as package data and ``pyco build`` needs ``--modelica`` and ``--out``.
"""
from __future__ import annotations

from ..errors import PycoError
from ..export import commands
from ..export.commands import cmd_info, cmd_validate
from ..paths import checkout, fmu_dir, modelica_dir
from .output import check_out_dir

__all__ = ["cmd_build", "cmd_info", "cmd_validate"]


def cmd_build(args) -> int:
    if args.modelica is None:
        found = modelica_dir()
        if found is None:
            raise PycoError("--modelica: required outside a source checkout (pyco is installed without "
                            "its Modelica sources)")
        args.modelica = str(found)
    if args.out is None:
        if checkout() is None:
            raise PycoError("--out: required outside a source checkout (the installed FMUs are package data)")
        args.out = str(fmu_dir())
    check_out_dir(args.out)
    return commands.cmd_build(args)

