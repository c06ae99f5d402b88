"""Plant models (pure numpy, no FMI)."""
