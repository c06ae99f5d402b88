"""Signal sources (pure numpy, no FMI)."""
