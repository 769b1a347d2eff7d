"""Exact Pyomo formulations and solver back ends; importing registers them."""
