"""owmr: tools for the omni-wheel mobile robot (firmware, plant, planner, CAN)."""

__version__ = "0.1.0"
