"""The Nav-HTM paper's online experiment in-process: the Nav-HTM drives the pure corridor world.

The same loop as the lockstep DDS graph of ``nav_htm_online`` (bridge, encoder, Nav-HTM node),
without the processes: per control period (1 s) the camera frame is categorised by the trained
:class:`~nav_htm.image_category.ImageCategoryClassifier`, the ROI minimum depth taken from the
depth frame, and :meth:`nav_htm.model.NavHTM.step` gets them with the command in force (zero
before the first prediction, then the model's own previous prediction, as the node feeds it
back) and the landmark bearing of the RGB-D frame
(:func:`sensorimotor_common.rgbd.landmark_bearing`); the predicted command drives the next
period.  The run ends as ``nav_htm_online``'s does (:func:`applications.nav_htm_online.run_end`)
or after ``max_steps`` predictions.

:data:`VARIANTS` names the world variations of the online rate (start and layout variation of
:class:`~sim_bridge.worlds.corridor.CorridorWorld`); :func:`wilson_interval` is the rate's 95 %
interval.  :func:`drive_route` is what sweeps and tests use; the DDS graph gives the reported
rate (``nav_htm_experiments``).
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from sensorimotor_common.statistics import wilson_interval

__all__ = ['VARIANTS', 'ClosedLoopRun', 'drive_route', 'route_completed', 'wilson_interval']

VARIANTS = {
    # name: CorridorWorld keyword arguments (radians); see sim_bridge.worlds.corridor
    'default': {},
    'start': {'start_jitter': (0.10, math.radians(5.0))},
    'layout': {'start_jitter': (0.10, math.radians(5.0)), 'layout_jitter': 0.20,
               'chair_turn': math.radians(20.0)},
}
"""World variations of the online rate: ``default`` (the demonstrations' variation: start std
3 cm and 2 deg, wheel gains, sensor noise), ``start`` (start std 10 cm and 5 deg, up to 30 cm
and 15 deg) and ``layout`` (that start, the doors, chair and cabinet up to 20 cm off their
places and the chair turned up to 20 deg)."""

BRIDGE_PARAMETERS = {
    'default': {},
    'start': {'start_jitter': 0.10, 'start_yaw_jitter': 5.0},
    'layout': {'start_jitter': 0.10, 'start_yaw_jitter': 5.0, 'layout_jitter': 0.20,
               'chair_turn': 20.0},
}
"""The same variations as ``sim_bridge`` parameters (metres and degrees)."""

BEHAVIOURS = ('through_open_door', 'closed_door_ok', 'chair_turn_ok', 'cabinet_stop')
"""The four behaviours of the Nav-HTM paper's route, keys of
:func:`applications.nav_htm_online.behaviours`: through the open door, stopped 0.40 +- 0.10 m
before the closed door, turned left 0.40 +- 0.10 m from the chair, stopped 0.40 +- 0.10 m
before the cabinet at the end."""




def route_completed(behaviours: dict) -> bool:
    """All four behaviours of the route shown."""
    return all(bool(behaviours.get(k)) for k in BEHAVIOURS)


@dataclass
class ClosedLoopRun:
    """One closed-loop run: ``route`` [[t s, x m, y m, yaw rad], ...] (ground truth, one per
    sample, the start first), ``predictions`` [(t s, v m/s, w rad/s)], ``inputs``
    [(category, min depth m, v_in, w_in, landmark bearing deg)] per sample, ``world``
    (``describe()``), ``status`` ('stopped' or 'step_budget'), ``step_seconds`` (model step
    times)."""

    route: list
    predictions: list
    inputs: list
    world: dict
    status: str
    step_seconds: list


def drive_route(model, classifier, seed: int, variant: str = 'default', max_steps: int = 200,
                stop_steps: int = 5, world_kwargs: dict | None = None) -> ClosedLoopRun:
    """Drive the corridor world of ``seed`` (variation ``variant`` of :data:`VARIANTS`, or
    ``world_kwargs``) closed loop with ``model`` (a trained :class:`~nav_htm.model.NavHTM`) and
    ``classifier``; the model is reset before and after."""
    import time

    import pybullet as pb

    from sensorimotor_common.rgbd import landmark_bearing, roi_min_depth
    from applications.nav_htm_online import run_end
    from sim_bridge.worlds.corridor import BaseCommand, CorridorWorld
    kwargs = dict(VARIANTS[variant]) if world_kwargs is None else dict(world_kwargs)
    client = pb.connect(pb.DIRECT)
    try:
        world = CorridorWorld(client, seed=int(seed), **kwargs)
        obs = world.reset(int(seed))
        description = world.describe()
        model.reset()
        feedback = (0.0, 0.0)        # the encoder's command in force before the first one
        route = [[obs.time, *obs.true_pose]]
        predictions, inputs, times = [], [], []
        status = 'step_budget'
        for _ in range(int(max_steps)):
            k, _ = classifier.predict_index(obs.color, 'rgb8')
            d = roi_min_depth(obs.depth)
            b = landmark_bearing(obs.color, obs.depth, model.config.encoding.bearing)
            inputs.append((int(k), d, *feedback, b))
            t0 = time.perf_counter()
            p = model.step(int(k), d, *feedback, b)
            times.append(time.perf_counter() - t0)
            v, w = float(p.v_mps), float(p.w_radps)
            if not (math.isfinite(v) and math.isfinite(w)):
                v, w = 0.0, 0.0
            predictions.append((obs.time, v, w))
            feedback = (v, w)
            if run_end(predictions, stop_steps) is not None:
                status = 'stopped'
                break
            obs = world.step(BaseCommand(v, w))
            route.append([obs.time, *obs.true_pose])
        world.close()
    finally:
        pb.disconnect(client)
        model.reset()
    return ClosedLoopRun(route, predictions, inputs, description, status, times)
