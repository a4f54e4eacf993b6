"""
imageform.sensor: the camera's sensor, its EMVA 1288 measurement and its raw files
==================================================================================

- :mod:`~imageform.sensor.model`: the EMVA 1288 linear camera model, from film illuminance to digital numbers
  (:class:`Sensor`, :func:`expose`); its public names are re-exported here;
- :mod:`~imageform.sensor.emva1288`: the ``imageform emva1288`` measurement (series, analysis, report);
- :mod:`~imageform.sensor.rawfile`: DN as 16-bit PNG and TIFF files;
- :mod:`~imageform.sensor.spectral`: the colour sensor's spectral sensitivities (curves per photon) and the
  spectral integral of its photo-electrons.

References
----------
:cite:`EMVA1288` EMVA Standard 1288, release 4.0 (2021).
"""

from .model import (
    CFA_PATTERNS,
    CLIPS,
    COLOUR_CHANNELS,
    MAX_MEAN_ELECTRONS,
    MC_NOISE_FRACTION,
    Sensor,
    cfa_channels,
    check_mean_electrons,
    clipping_record,
    clipping_warning,
    digitise,
    dn_variance,
    electrons_per_pixel,
    expose,
    mean_dn,
    monte_carlo_noise_ratio,
    photons_per_pixel,
    saturation_dn,
    spectral_sensitivity_file,
)

__all__ = ["CFA_PATTERNS", "Sensor", "expose", "photons_per_pixel", "electrons_per_pixel", "mean_dn", "dn_variance",
           "cfa_channels", "MC_NOISE_FRACTION", "monte_carlo_noise_ratio", "MAX_MEAN_ELECTRONS", "digitise",
           "check_mean_electrons", "COLOUR_CHANNELS", "spectral_sensitivity_file",
           "CLIPS", "clipping_record", "clipping_warning", "saturation_dn"]
