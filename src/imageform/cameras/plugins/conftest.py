"""Doctest collection of the plugin modules: each defines its class on the current Mitsuba variant's
``mi.Sensor`` when it is imported (as Mitsuba's own Python plugins do), so a variant is set before pytest
imports them."""

import mitsuba as mi

from imageform.variants import select_variant

if mi.variant() is None:
    mi.set_variant(select_variant("mono"))
