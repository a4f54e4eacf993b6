"""
imageform.isp: the image processing, from a sensor's DN to a picture
====================================================================

- :mod:`~imageform.isp.settings`: the ``[isp]`` table (:class:`IspSettings`, :func:`isp_from_table`);
- :mod:`~imageform.isp.pipeline`: the steps (black level, white balance, demosaicing, colour correction,
  exposure, sRGB encoding; :func:`process`);
- :mod:`~imageform.isp.ccm`: the colour correction matrix's constrained fit and its ``ccm.json``;
- :mod:`~imageform.isp.colorchecker`: the ColorChecker's reference colours, a camera's patch responses and
  Delta E 2000;
- :mod:`~imageform.isp.picture`: the processed picture as PNG, JPEG or TIFF;
- :mod:`~imageform.isp.output`: a render's processed picture, checked before the render and written after;
- :mod:`~imageform.isp.chart`: the ColorChecker through a camera (the chart scene, its patches on the film,
  the fitted matrix, the report).

References
----------
:cite:`Ramanath2005` R. Ramanath et al., "Color image processing pipeline", IEEE Signal Process. Mag. 22
(2005) 34-43.
"""

from .pipeline import IspResult, process
from .settings import IspSettings, isp_from_table

__all__ = ["IspResult", "IspSettings", "isp_from_table", "process"]
