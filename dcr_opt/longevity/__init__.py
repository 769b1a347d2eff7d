"""Network longevity over repeated collection rounds: the simulation and its figures.

- :mod:`.simulation`: rounds of sensing, one tour per strategy, radio energy, deaths;
- :mod:`.plots`: ``alive.png``, ``delivered.png``, ``lifetime.png`` (matplotlib, imported
  only when figures are written).

The simulation's public names are re-exported here (``from dcr_opt.longevity import
simulate``).
"""

from .simulation import (
    THESIS,
    THESIS_BUDGET,
    THESIS_STORE_J,
    THESIS_SWEEP,
    LongevityConfig,
    RoundRecord,
    Strategy,
    StrategyHistory,
    lifetime_sweep,
    markdown_section,
    simulate,
    write_rounds_csv,
)

__all__ = ["THESIS", "THESIS_BUDGET", "THESIS_STORE_J", "THESIS_SWEEP", "LongevityConfig",
           "RoundRecord", "Strategy", "StrategyHistory", "lifetime_sweep", "markdown_section",
           "simulate", "write_rounds_csv"]
