"""Physical constants shared by every stage (SI units)."""

__all__ = ["WATER_DENSITY", "WATER_VISCOSITY"]

#: Density of water [kg/m^3].
WATER_DENSITY = 1000.0
#: Kinematic viscosity of water at about 20 °C [m^2/s].
WATER_VISCOSITY = 1.0e-6
