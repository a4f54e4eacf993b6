"""
Procedures that render
======================

The application layer above :mod:`imageform.scene`: each procedure renders scenes through
:func:`imageform.scene.render.render` and turns the films into a result of its own.

- :mod:`~imageform.procedures.emva1288`: the EMVA 1288 measurement run (``imageform emva1288``);
- :mod:`~imageform.procedures.chart`: the ColorChecker characterisation (``imageform colorchecker``);
- :mod:`~imageform.procedures.focus`: autofocus by the gradient of the film's sharpness (``imageform focus``);
- :mod:`~imageform.procedures.inverse`: inverse fits of scene keys to a measured film;
- :mod:`~imageform.procedures.lens_report`: a real lens's report (``imageform lens``);
- :mod:`~imageform.procedures.simulate`: pictures and RGB-D frames through a camera (``imageform simulate``).

The layers below (:mod:`imageform.sensor`, :mod:`imageform.isp`, :mod:`imageform.optics`) never render; the
layers above (:mod:`imageform.sweeps`, :mod:`imageform.validate`, :mod:`imageform.cli`) call these.
"""
