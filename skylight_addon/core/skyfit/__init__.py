"""Which sky was it: the CIE general skies, the traditional overcast, gensky's intermediate sky
and the Perez all-weather sky fitted to a calibrated fisheye sky photograph.

One topic per module: :mod:`.candidates` (the sky patterns), :mod:`.observation` (the
photograph's Tregenza patches, with its masks), :mod:`.fit` (levels, residuals, ranking, Perez),
:mod:`.figures` (the patch and residual maps), :mod:`.world` (the fitted sky as world lighting,
``fit:`` specs) and :mod:`.outputs` (fit.json and the figures written).
"""

from .candidates import CANDIDATES, candidate
from .fit import SkyFit, fit_sky
from .observation import FitOptions, observe

__all__ = ["CANDIDATES", "candidate", "SkyFit", "fit_sky", "FitOptions", "observe"]
