"""expose() of a colour sensor's image (S.R, S.G, S.B: electrons per second of the rendered pixel) honours
``pixel_area``: the same film irradiance on a pixel of another area gives electrons in proportion."""

import numpy as np
import pytest

from imageform.image import Image
from imageform.sensor import Sensor, expose

SENSOR = {"exposure_time": 1.0, "quantum_efficiency": 0.5, "gain": 1.0, "dark_noise": 0.0, "bits": 16,
          "full_well": 1e6, "spectral_sensitivity": "Nikon 5100 (NPL)"}


def _rates(pitch_mm=0.001):
    rates = np.zeros((8, 8, 4), np.float32)
    rates[..., 0], rates[..., 1], rates[..., 2] = 1e6, 2e6, 3e6           # e-/s; t = 1 ms: 1000, 2000, 3000 e-
    u = np.arange(8) * pitch_mm
    return Image(data=rates, channels=("S.R", "S.G", "S.B", "Y"), u=u, v=u, metadata={})


@pytest.mark.parametrize("area_ratio", [1.0, 4.0, 0.25])
def test_pixel_area_scales_a_colour_sensors_electrons(area_ratio):
    sensor = Sensor.from_table(SENSOR)
    rendered = (0.001 * 1e-3) ** 2                                       # 1 um pitch, m^2
    dn = expose(_rates(), sensor, seed=1, pixel_area=rendered * area_ratio)
    for name, electrons in zip(("DN.R", "DN.G", "DN.B"), (1000, 2000, 3000), strict=True):
        mean = electrons * area_ratio
        # Poisson over 64 pixels (gain 1, no read noise): the mean within 5 SE (+ 1/2 DN of rounding)
        assert abs(dn[name].mean() - mean) < 5 * np.sqrt(mean / 64) + 0.5, (name, dn[name].mean(), mean)
    same = expose(_rates(), sensor, seed=1)                               # no pixel_area: the rendered pixel
    assert abs(same["DN.G"].mean() - 2000) < 5 * np.sqrt(2000 / 64) + 0.5


def test_a_bad_pixel_area_is_refused_for_a_colour_sensor():
    with pytest.raises(ValueError, match=r"pixel_area = -1\.0 is out of range"):
        expose(_rates(), Sensor.from_table(SENSOR), pixel_area=-1.0)
