"""FMU: road profile under the front and rear tyres of the half car (bump S1, three-tone S2, random)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.halfcar_road import HalfCarRoad


class HalfCarRoadSlave(BlockSlave):
    block_class = HalfCarRoad
    fmu_name = "halfcar_road"
