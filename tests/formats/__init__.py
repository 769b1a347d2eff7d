"""Tests of ``dcr_opt.formats``."""
