"""Registers the exact methods ``mtz`` and ``lazy``."""

from __future__ import annotations

from functools import partial

from . import lazy, mtz
from .driver import Formulation, register_formulation
from .separation import fractional_gsecs

MTZ = Formulation("mtz", mtz.build_model, mtz.set_start, mtz.route_from_values)
MTZ_DL = Formulation("mtz-dl", partial(mtz.build_model, lifted=True), mtz.set_start,
                     mtz.route_from_values)
LAZY = Formulation("lazy", lazy.build_model, lazy.set_start, lazy.route_from_values,
                   add_cut=lazy.add_gsec, separate=fractional_gsecs)

register_formulation(MTZ, "MTZ formulation (thesis ILP, corrected), one MIP solve")
register_formulation(MTZ_DL, "MTZ with Desrochers-Laporte lifting, one MIP solve")
register_formulation(LAZY, "Undirected formulation with GSECs: root cuts, reduced-cost fixing,"
                           " re-solve loop")
