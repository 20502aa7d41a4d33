"""World registry: name -> class.  Every world is a plain object driven by the bridge node.

A world receives its pybullet client id, never owns the loop, and exposes::

    world = WorldClass(client_id, seed=..., **params)
    world.reset(seed)                       # deterministic for a seed
    obs = world.step(command, dt)           # advance dt seconds of sim time under `command`
    world.control_period                    # seconds of sim time per bridge step (lockstep)

``command`` and ``obs`` are plain dataclasses of numpy arrays and floats (see each world).
"""
from __future__ import annotations

WORLDS: dict[str, str] = {
    # name: 'module:Class', imported lazily so an unknown name fails before pybullet loads
    'corridor': 'sim_bridge.worlds.corridor:CorridorWorld',
    'docking': 'sim_bridge.worlds.docking:DockingWorld',
    'arm': 'sim_bridge.worlds.arm:ArmWorld',
}


def world_class(name: str):
    """The class of the world called ``name``; ValueError naming the known worlds otherwise."""
    import importlib
    if name not in WORLDS:
        raise ValueError(f'unknown world {name!r}; known worlds: {", ".join(sorted(WORLDS))}')
    module, cls = WORLDS[name].split(':')
    return getattr(importlib.import_module(module), cls)


def world_description(name: str, seed: int = 0, **params) -> dict:
    """What the world ``name`` of ``seed`` publishes on /sim/world_info (its ``describe()``),
    made in a pybullet DIRECT client of its own (disconnected again)."""
    from sim_bridge.worlds._pybullet import import_pybullet
    cls = world_class(name)
    pb = import_pybullet()
    client = pb.connect(pb.DIRECT)
    try:
        return cls(client, seed=seed, **params).describe()
    finally:
        pb.disconnect(client)
