"""
Bit-identical light tracing
===========================

Mitsuba's light tracer (``ptracer``) adds every splat to the film with an atomic
float add from whichever thread traced it. Float addition is not associative, so
the film's last bits depend on thread timing: with more than one thread, two runs
of one scene and seed differ.

:func:`render_light_traced` runs the same estimator in two steps that are each
independent of the thread count:

1. **Trace** (every core). One Dr.Jit kernel traces each light path and records,
   for every connection to the camera (the emitter itself, then each bounce), the
   pixel it lands on and its value, at a fixed place in memory (lane ``i``,
   connection ``k``). Each lane's arithmetic is the same whichever thread runs it,
   so the records are bit-identical for any thread count.
2. **Sum** (in a fixed order). The records are added into a float64 film with
   :func:`numpy.bincount`, which adds them one after another in record order
   (part, chunk, connection, then lane). No atomics, no rounding that depends on timing, and
   float64 sums: the rounding error of a pixel's sum is at most
   ``n * 2**-53`` relative for ``n`` splats (Higham 2002, eq. 4.4), far below the
   float32 atomics of ``ptracer`` (``n * 2**-24``).

The estimator is Mitsuba's ``ptracer`` (``AdjointIntegrator``) step for step,
including the order in which it draws sampler dimensions, so the same seed gives
the same light paths as ``mi.render`` with ``ptracer`` in a scene with one
emitter: the two films agree pixel by pixel to float32 rounding
(``tests/scene/test_lighttrace.py``).

A fixed emitter order: Mitsuba lists a loaded scene's emitters in an order that
can change from one load to the next (measured: ten plane or box emitters, six
loads, six orders, with ``parallel`` loading on or off; disks and spheres kept
theirs), and picks an emitter by its place in that list. Here emitters are
picked, uniformly as Mitsuba does, from the list sorted by their scene-dict keys
(the shape's for an area emitter), so that a scene loaded again gives the same
paths.

Bounded memory: a record is ``4 + 4 * channels`` bytes (pixel index, value),
one per camera connection (the emitter seen directly, then one per bounce
before ``max_depth``), at most :data:`CHUNK_DEPTH` per light path at once:
deeper paths (``max_depth`` above it, or -1, unbounded) are traced that many
connections at a time, their state kept between chunks, and each chunk's
records summed before the next. A render is split into
parts of whole groups of ``spp`` light paths so that the records of a part stay
under :data:`RECORD_BYTES_PER_PART`; part ``j > 0`` is seeded with
:func:`part_seed`. The number of parts depends on the scene only (film size,
spp, depth, channels), never on the machine's threads.

References
----------
- Mitsuba 3.9.1, ``src/integrators/ptracer.cpp`` and ``AdjointIntegrator::render``
  (``src/render/integrator.cpp``): the estimator and its sample scale.
- E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*, PhD
  thesis, Stanford 1997, sec. 5.3 (adjoint BSDF with shading normals).
- N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM
  2002, sec. 4.2 (error bound of recursive summation).

Examples
--------
>>> supports(3), supports(-1), supports(-2), record_count(3), record_count(-1)
(True, True, False, 3, 16)
>>> part_seed(7, 0)
7
"""

from __future__ import annotations

import numpy as np

from .memory import MEMORY_FRACTION, available_memory

__all__ = ["render_light_traced", "supports", "record_count", "part_seed", "part_plan", "memory_estimate",
           "emitter_key", "emitters_in_fixed_order", "CHUNK_DEPTH", "STATE_BYTES", "RECORD_BYTES_PER_PART",
           "PEAK_PER_RECORD_BYTES", "RR_DEPTH"]

CHUNK_DEPTH = 16
"""Connections recorded per light path at once. Deeper paths (``max_depth`` > 16 or -1, unbounded) are traced
16 connections at a time: the paths' state is kept between chunks and each chunk's records are summed before
the next (in chunk order, so the sum's order stays fixed)."""

STATE_BYTES = 256
"""Bytes of one light path's state between chunks: two copies (the chunk's input and output) of its ray,
throughput, preliminary intersection, eta, depth and sampler state, 100 to 130 bytes counted from the types
(mono to spectral), rounded up."""

RECORD_BYTES_PER_PART = 1 << 27
"""Bytes of splat records held at once (128 MiB); a render with more is split into parts. The peak is at
most :data:`PEAK_PER_RECORD_BYTES` times this (:func:`memory_estimate`)."""

PEAK_PER_RECORD_BYTES = 4
"""Peak bytes per byte of records, rounded up from 3.5: the records, the indices of the hits among them (at
most half as large) and the hits gathered as int64 and float64 (at most twice as large), which numpy then
reads in place."""

RR_DEPTH = 5
"""Depth after which Russian roulette may end a path: ``ptracer``'s default ``rr_depth``, which imageform keeps."""


def supports(max_depth: int) -> bool:
    """Whether :func:`render_light_traced` covers ``max_depth``: every depth ptracer takes (-1, unbounded, or >= 0)."""
    return isinstance(max_depth, int) and not isinstance(max_depth, bool) and max_depth >= -1


def record_count(max_depth: int) -> int:
    """Records one light path holds at once: one per camera connection (the emitter seen directly, then one per
    bounce before ``max_depth``), at most :data:`CHUNK_DEPTH`."""
    if not supports(max_depth):
        raise ValueError(f"max_depth = {max_depth!r} is out of range: must be an integer >= -1")
    return CHUNK_DEPTH if max_depth == -1 else min(max_depth, CHUNK_DEPTH)


def _lane_bytes(max_depth: int, channels: int) -> int:
    chunked = max_depth == -1 or max_depth > CHUNK_DEPTH
    return record_count(max_depth) * (4 + 4 * channels) + (STATE_BYTES if chunked else 0)


def part_seed(seed: int, part: int) -> int:
    """Sampler seed of part ``part`` of a render seeded ``seed``; part 0 keeps ``seed`` (the paths of ``mi.render``)."""
    if part == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(part)]).generate_state(1, dtype=np.uint32)[0])


def memory_estimate(pixels: int, spp: int, max_depth: int, channels: int) -> int:
    """Peak bytes of :func:`render_light_traced`'s records (and paths' state), and its float64 film."""
    lane_bytes = _lane_bytes(max_depth, channels)
    part = min(pixels * spp * lane_bytes, max(RECORD_BYTES_PER_PART, spp * lane_bytes))
    return PEAK_PER_RECORD_BYTES * part + 8 * channels * (pixels + 1)


def part_plan(pixels: int, spp: int, max_depth: int, channels: int,
              budget: int = RECORD_BYTES_PER_PART) -> list[int]:
    """Pixels' worth of light paths (groups of ``spp``) in each part, so that a part's records (and the paths'
    state, when traced in chunks) fit ``budget`` bytes."""
    per_group = max(1, spp * _lane_bytes(max_depth, channels))
    groups = max(1, budget // per_group)
    full, rest = divmod(pixels, groups)
    return [groups] * full + ([rest] if rest else [])


def render_light_traced(mi, scene, *, seed: int, spp: int, max_depth: int) -> np.ndarray:
    """Film of Mitsuba's light tracer, bit-identical for any thread count.

    Parameters
    ----------
    mi : module
        Mitsuba, its variant set (a JIT variant: ``llvm_*`` or ``cuda_*``).
    scene : mitsuba.Scene
        A loaded scene whose sensor has an ``hdrfilm`` with a box filter and no crop.
    seed : int
        Sampler seed, as ``mi.render``'s.
    spp : int
        Light paths per film pixel (``mi.render``'s ``spp``).
    max_depth : int
        Longest path, as ``ptracer``'s (-1: unbounded, ended by Russian roulette).

    Returns
    -------
    numpy.ndarray
        float64 array (rows, columns, channels): the film ``mi.render`` returns for
        ``ptracer`` (each splat times ``1 / spp``), in the film's units.
    """
    import drjit as dr

    if not supports(max_depth):
        raise ValueError(f"max_depth = {max_depth!r} is out of range: must be an integer >= -1")
    if isinstance(spp, bool) or int(spp) != spp or spp < 1:
        raise ValueError(f"spp = {spp!r} is out of range: must be an integer >= 1")
    sensor = scene.sensors()[0]
    film = sensor.film()
    width, height = (int(n) for n in film.size())
    crop = film.crop_size()
    if (int(crop[0]), int(crop[1])) != (width, height) or not film.rfilter().is_box_filter() or film.sample_border():
        raise ValueError("the film must have a box filter, no crop window and no sample border for light tracing")
    if "polarized" in mi.variant():
        raise ValueError(f"variant {mi.variant()!r} is not supported by the bit-identical light tracer: use a mono, "
                         "rgb or spectral variant (or render.deterministic = false)")
    channels = _channel_count(mi)
    probe = sensor.sampler().clone()
    probe.set_sample_count(int(spp))
    spp = int(probe.sample_count())       # as mi.render: a sampler may round spp (multijitter, stratified)
    pixels = width * height
    if spp * record_count(max_depth) >= 2**31:
        raise ValueError(f"spp = {spp} is out of range for light tracing at max_depth = {max_depth}: at most "
                         f"{(2**31 - 1) // record_count(max_depth)} in one pass (Dr.Jit's index range)")

    need = memory_estimate(pixels, spp, max_depth, channels)
    if need > MEMORY_FRACTION * available_memory():
        raise ValueError(f"spp = {spp} is out of range here: light tracing's splat records need about "
                         f"{need / 1e9:.3g} GB, {MEMORY_FRACTION * available_memory() / 1e9:.3g} GB can be used")
    out = np.zeros((pixels + 1) * channels, dtype=np.float64)     # bin `pixels`: splats that miss the film
    if max_depth == 0 or not scene.emitters():
        return out[:pixels * channels].reshape(height, width, channels)
    emitters = emitters_in_fixed_order(scene)

    def add(hits):
        index, value = hits
        for c in range(channels):          # one after another, in record order (part, chunk, connection, lane)
            out[c::channels] += np.bincount(index, weights=value[c], minlength=pixels + 1)

    pending = None
    for part, groups in enumerate(part_plan(pixels, spp, max_depth, channels)):
        for finish in _trace(mi, dr, scene, sensor, emitters, part_seed(seed, part), spp, groups * spp,
                             max_depth, (width, height), channels):
            # the kernel of this chunk runs (Dr.Jit launches it asynchronously) while numpy sums the last
            # chunk's hits: the sum's order is unchanged
            if pending is not None:
                add(pending)
                pending = None             # freed before the next hits are gathered (memory_estimate)
            pending = finish()
    if pending is not None:
        add(pending)
    return out[:pixels * channels].reshape(height, width, channels) / spp


def emitter_key(emitter) -> str:
    """An emitter's scene-dict key: its shape's for an area emitter, its own otherwise."""
    shape = emitter.get_shape()
    return str(shape.id() if shape is not None else emitter.id())


def emitters_in_fixed_order(scene) -> list:
    """The scene's emitters sorted by :func:`emitter_key` (Mitsuba's own list changes order from load to load)."""
    emitters = sorted(scene.emitters(), key=emitter_key)
    keys = [emitter_key(e) for e in emitters]
    for e, key in zip(emitters, keys, strict=True):
        if e.sampling_weight() != 1.0:
            raise ValueError(f"emitter {key!r}: sampling_weight = {e.sampling_weight()!r} is out of range: the "
                             "bit-identical light tracer samples emitters uniformly (sampling_weight = 1)")
    duplicates = sorted({k for k in keys if keys.count(k) > 1})
    if duplicates:
        raise ValueError(f"emitters {duplicates} share a scene key: the bit-identical light tracer orders emitters "
                         "by their keys, which must be unique")
    return emitters


def _channel_count(mi) -> int:
    variant = mi.variant()
    return 1 if "mono" in variant else 3


def _film_value(mi, spectrum, wavelengths, active):
    """What the film's block stores for a splat of ``spectrum`` (mono: the value; rgb: R, G, B; spectral: X, Y, Z)."""
    variant = mi.variant()
    if "mono" in variant:
        return [spectrum[0]]
    if "spectral" in variant:
        xyz = mi.spectrum_to_xyz(spectrum, wavelengths, active)
        return [xyz[0], xyz[1], xyz[2]]
    return [spectrum[0], spectrum[1], spectrum[2]]


def _trace(mi, dr, scene, sensor, emitters, seed, spp, lanes, max_depth, size, channels):
    """Trace ``lanes`` light paths. Yields, chunk by chunk once its kernel is launched, a function that waits
    for it and returns the hits' pixel indices and values (numpy) in record order."""
    sampler = sensor.sampler().clone()
    sampler.set_sample_count(spp)
    sampler.set_samples_per_wavefront(spp)
    sampler.seed(seed, lanes)
    width, height = size
    miss = width * height
    records = record_count(max_depth)
    # record k of lane i at k * lanes + i (k: the connection's depth within its chunk): a fixed place,
    # whichever thread traces the lane
    buffers = {}
    chunk = {"base": 0}

    def new_buffers():
        buffers["index"] = dr.full(mi.UInt32, miss, records * lanes)
        buffers["value"] = dr.empty(mi.Float, records * lanes * channels)   # read only where a hit wrote it

    new_buffers()
    lane = dr.arange(mi.UInt32, lanes)
    table = mi.EmitterPtr(emitters)
    count = len(emitters)

    def sample_emitter(sample):
        """Scene::sample_emitter (uniform) over the emitters in fixed order: index, weight, the sample reused."""
        if count == 1:
            return dr.zeros(mi.UInt32, lanes), mi.Float(1.0), sample
        scaled = sample * count
        index = dr.minimum(mi.UInt32(scaled), count - 1)
        return index, mi.Float(count), scaled - mi.Float(index)

    def connect(si, ds, weight, active, bsdf, depth):
        """ptracer's connect_sensor: shadow ray, foreshortening or adjoint BSDF; records the pixel and value."""
        active = active & (ds.pdf > 0) & dr.any(weight != 0)
        ray = si.spawn_ray_to(ds.p)
        active &= ~scene.ray_test(ray, active)
        local = si.to_local(ray.d)
        cos_local = mi.Frame3f.cos_theta(local)
        if bsdf is None:
            # an emitter seen directly: the foreshortening of its surface; none behind it
            on_surface = si.shape != None  # noqa: E711 - Dr.Jit pointer comparison, lane by lane
            surface = mi.Spectrum(dr.select(on_surface, dr.maximum(0.0, cos_local),
                                            dr.select(cos_local <= 0, 0.0, 1.0)))
        else:
            ctx = mi.BSDFContext(mi.TransportMode.Importance)
            wi_geo = dr.dot(si.n, si.to_world(si.wi))
            wo_geo = dr.dot(si.n, ray.d)
            valid = (wi_geo * mi.Frame3f.cos_theta(si.wi) > 0) & (wo_geo * cos_local > 0)
            correction = dr.select(valid, dr.abs((mi.Frame3f.cos_theta(si.wi) * wo_geo) / (cos_local * wi_geo)), 0.0)
            surface = correction * bsdf.eval(ctx, si, local, active)
        value = weight * surface
        column = mi.Int32(dr.floor(ds.uv.x))
        row = mi.Int32(dr.floor(ds.uv.y))
        active &= (column >= 0) & (column < width) & (row >= 0) & (row < height)
        slot = mi.UInt32(depth - chunk["base"]) * lanes + lane
        dr.scatter(buffers["index"], mi.UInt32(row) * width + mi.UInt32(column), slot, active)
        for c, v in enumerate(_film_value(mi, value, si.wavelengths, active)):
            dr.scatter(buffers["value"], v, slot * channels + c, active)

    # 1. the emitter seen directly (ptracer's sample_visible_emitters)
    time = mi.Float(sensor.shutter_open())
    if sensor.shutter_open_time() > 0:
        time += sampler.next_1d() * sensor.shutter_open_time()
    emitter_index, emitter_index_weight, _ = sample_emitter(sampler.next_1d())
    emitter = dr.gather(mi.EmitterPtr, table, emitter_index)
    flags = emitter.flags()
    active = ~mi.has_flag(flags, mi.EmitterFlags.Delta)
    is_infinite = mi.has_flag(flags, mi.EmitterFlags.Infinite)
    emitter_weight = dr.zeros(mi.Spectrum, lanes)
    si = dr.zeros(mi.SurfaceInteraction3f, lanes)
    no_wavelengths = dr.zeros(type(si.wavelengths), lanes)
    active_e = active & is_infinite
    if hasattr(mi.EmitterFlags, "Medium"):            # Mitsuba > 3.9: medium emitters are not sampled here
        active_e &= ~mi.has_flag(flags, mi.EmitterFlags.Medium)
    reference = dr.zeros(mi.Interaction3f, lanes)
    reference.time = time
    reference.p = mi.Point3f(sensor.world_transform().translation())
    ds, _ = emitter.sample_direction(reference, sampler.next_2d(active), active_e)
    emitter_weight[active_e] = dr.select(ds.pdf > 0, dr.rcp(ds.pdf), 0.0) * dr.square(ds.dist)
    ps = dr.zeros(mi.PositionSample3f, lanes)
    ps.p, ps.n, ps.uv, ps.time, ps.pdf, ps.delta = ds.p, ds.n, ds.uv, ds.time, ds.pdf, ds.delta
    si[active_e] = mi.SurfaceInteraction3f(ps, no_wavelengths)
    active_e = active & ~is_infinite
    ps, position_weight = emitter.sample_position(time, sampler.next_2d(active), active_e)
    emitter_weight[active_e] = position_weight
    si[active_e] = mi.SurfaceInteraction3f(ps, no_wavelengths)
    sensor_ds, sensor_weight = sensor.sample_direction(si, sampler.next_2d(), active)
    si.wi = sensor_ds.d
    wavelengths, wavelength_weight = emitter.sample_wavelengths(si, sampler.next_1d(active), active)
    si.wavelengths = wavelengths
    si.shape = emitter.get_shape()
    weight = emitter_index_weight * emitter_weight * wavelength_weight * sensor_weight
    connect(si, sensor_ds, weight, active, None, 0)

    # 2. light paths (ptracer's prepare_ray and trace_light_ray)
    time = mi.Float(sensor.shutter_open())
    if sensor.shutter_open_time() > 0:
        time += sampler.next_1d() * sensor.shutter_open_time()
    wavelength_sample = sampler.next_1d()
    direction_sample = sampler.next_2d()
    position_sample = sampler.next_2d()
    # Scene::sample_emitter_ray over the emitters in fixed order
    emitter_index, emitter_index_weight, reused = sample_emitter(wavelength_sample)
    emitter = dr.gather(mi.EmitterPtr, table, emitter_index)
    ray, throughput = emitter.sample_ray(time, reused, direction_sample, position_sample, True)
    throughput = throughput * emitter_index_weight
    active = dr.max(throughput) != 0
    # the loop carries the preliminary intersection (smaller than a surface interaction), as ptracer does
    pi = scene.ray_intersect_preliminary(ray, False, active)
    active &= pi.is_valid() & (max_depth < 0 or 1 < max_depth)
    ctx = mi.BSDFContext(mi.TransportMode.Importance)

    def body(active, depth, ray, throughput, pi, eta, sampler):
        si = pi.compute_surface_interaction(ray, mi.RayFlags.All)
        bsdf = si.bsdf(ray)
        sensor_ds, sensor_weight = sensor.sample_direction(si, sampler.next_2d(), active)
        connect(si, sensor_ds, throughput * sensor_weight, active, bsdf, depth)
        # ptracer.cpp passes next_1d() and next_2d() as arguments of one call, whose order C++ leaves open; the
        # Linux wheels evaluate them right to left (measured: the same paths only in this order)
        sample_2d = sampler.next_2d(active)
        sample_1d = sampler.next_1d(active)
        bs, bsdf_value = bsdf.sample(ctx, si, sample_1d, sample_2d, active)
        wi_geo = dr.dot(si.n, -ray.d)
        wo_geo = dr.dot(si.n, si.to_world(bs.wo))
        active &= (wi_geo * mi.Frame3f.cos_theta(si.wi) > 0) & (wo_geo * mi.Frame3f.cos_theta(bs.wo) > 0)
        correction = dr.abs((mi.Frame3f.cos_theta(si.wi) * wo_geo) / (mi.Frame3f.cos_theta(bs.wo) * wi_geo))
        throughput = throughput * bsdf_value * correction
        eta = eta * bs.eta
        active &= dr.any(throughput != 0)
        depth = depth + 1
        if max_depth >= 0:
            active &= depth < max_depth
        use_rr = depth > RR_DEPTH                        # Russian roulette, as ptracer (rr_depth = 5)
        q = dr.minimum(dr.max(throughput) * dr.square(eta), 0.95)
        survive = sampler.next_1d(active) < q
        active = dr.select(use_rr, active & survive, active)
        throughput = dr.select(use_rr, throughput * dr.rcp(q), throughput)
        ray = si.spawn_ray(si.to_world(bs.wo))
        pi = scene.ray_intersect_preliminary(ray, False, active)
        active &= pi.is_valid()
        return active, depth, ray, throughput, pi, eta, sampler

    state = (active, mi.Int32(1), ray, throughput, pi, mi.Float(1.0), sampler)
    while True:
        end = chunk["base"] + records          # this chunk records depths base .. end - 1
        last = 0 <= max_depth <= end
        state = dr.while_loop(state, (lambda active, *_: active) if last else
                              (lambda active, depth, *_, end=end: active & (depth < end)), body,
                              label="imageform light tracer")
        if last:
            dr.eval(buffers["index"], buffers["value"])
        else:
            dr.eval(state, buffers["index"], buffers["value"])   # the paths go on in the next chunk
        chunk_buffers = dict(buffers)
        yield lambda chunk_buffers=chunk_buffers: _hits(mi, dr, chunk_buffers, miss, channels)
        if last or not dr.any(state[0]):
            return
        chunk["base"] = end
        new_buffers()


def _hits(mi, dr, buffers, miss, channels):
    """The records that reached the film, in record order: pixel indices (intp) and values (float64 per channel)."""
    dr.eval(buffers["index"], buffers["value"])
    hit = dr.compress(buffers["index"] != miss)          # in record order
    if dr.width(hit) == 0:                               # nothing reached the film
        buffers.clear()
        return np.zeros(0, dtype=np.intp), [np.zeros(0) for _ in range(channels)]
    # gathered straight to the types numpy's bincount works in (intp, float64), in one parallel kernel
    hit_index = mi.Int64(dr.gather(mi.UInt32, buffers["index"], hit))
    hit_value = [mi.Float64(dr.gather(mi.Float, buffers["value"], hit * channels + c)) for c in range(channels)]
    dr.eval(hit_index, hit_value)
    buffers.clear()
    return np.asarray(hit_index).view(np.intp), [np.asarray(v) for v in hit_value]
