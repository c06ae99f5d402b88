"""Controller models (pure numpy, no FMI)."""
