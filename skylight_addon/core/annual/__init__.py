"""Annual climate-based daylight: daylight coefficients, sky matrices and annual metrics.

``reinhart`` is the Reinhart sky subdivision (Radiance's patch numbering); ``sky_matrix`` the
hourly sky vectors of a weather file as gendaymtx makes them; ``plan`` the independent bakes
that measure the coefficients and their assembly; ``illuminance`` the hourly illuminance as a
matrix product; ``metrics`` DA, cDA, UDI, sDA, ASE and EN 17037; ``outputs`` the files of
``skylight annual``; ``progressive`` the metrics of the passes done and their standard errors;
``glare`` imageless annual DGP at views.
"""
