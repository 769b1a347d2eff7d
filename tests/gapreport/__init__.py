"""Tests of ``dcr_opt.gapreport``."""
