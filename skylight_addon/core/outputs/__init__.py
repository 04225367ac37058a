"""The render's writer: a calibrated render's camera image and sensor readings to the files of
``skylight render`` (``render.py``) and its sensor table (``sensor_table.py``). The pictures it
draws come from ``core.pictures``."""
