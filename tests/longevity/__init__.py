"""Tests of ``dcr_opt.longevity``."""
