"""Tests of ``dcr_opt.cli``."""
