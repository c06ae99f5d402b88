"""The pythonfmu authoring layer: any Block becomes a correctly declared FMI 2.0 CS FMU."""

from .slave import BlockSlave, slave_class

__all__ = ["BlockSlave", "slave_class"]
