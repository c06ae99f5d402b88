"""What a slave script imports: ``slave_class`` (and ``BlockSlave``), to make a block an FMU.

``from ftc_fmu.fmi import slave_class`` is the public name every script in ``fmus/`` and every
user's script uses; the class lives in the Python backend (:mod:`ftc_fmu.backends.python.slave`)
and is, whichever backend builds the FMU, its declaration (:mod:`ftc_fmu.fmu.declaration`).
"""

from ..backends.python.slave import BlockSlave, slave_class

__all__ = ["BlockSlave", "slave_class"]
