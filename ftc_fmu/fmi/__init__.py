"""The pythonfmu authoring layer: any Block becomes a correctly declared FMI 2.0 CS FMU."""

from .slave import BlockSlave

__all__ = ["BlockSlave"]
