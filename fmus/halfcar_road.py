"""FMU: road profile under the front and rear tyres of the half car (bump S1, three-tone S2, random)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.halfcar_road import HalfCarRoad

HalfcarRoadSlave = slave_class(HalfCarRoad, "halfcar_road")
