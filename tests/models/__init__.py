"""Tests of ``dcr_opt.models``."""
