"""HDR assembly from exposure brackets (the seed paper's section 2.1).

Modules, one job each: ``frames`` (reading frames and their exposures), ``response`` (camera
response recovery, camera profiles, hdrgen .rsp files), ``align`` (median threshold bitmap
alignment), ``merge`` (streaming weighted merge with saturation mask and deghosting),
``vignetting`` (per-aperture fall-off filters), ``dual_aperture`` (two-aperture sequences),
``colorchecker`` (ND colour-shift correction), ``calibrate`` (linear calibration to a meter
reading) and ``output`` (writing the HDR, its mask and its sidecar).
"""
