"""Tests of ``dcr_opt.heuristics``."""
