"""Measurement outputs that need no Blender: false-colour luminance maps, illuminance heat maps,
descriptive statistics and the sensor table (``illuminance.csv``)."""
