"""``/sim/world_info`` as a typed message (sensorimotor_interfaces/WorldInfo) and back.

A world's ``describe()`` is a nested dict of figures (the corridor's objects and route, the
docking shelf and landmark, the arm's muscles); the bridge adds its own settings (``bridge``:
mode, seed, trial seed, resets, trial start, image size, control period).  :func:`to_message`
puts the bridge settings, the objects and the route landmarks in typed fields and every other
figure in ``figures`` (``diagnostic_msgs/KeyValue``: dotted path, list items by index; the
value is a number, ``true``/``false``, ``null`` or text).  :func:`to_description` rebuilds the
very dict (``describe()`` plus ``bridge``) that consumers such as the corridor demonstrator
read, so the round trip is exact for JSON-like descriptions.  :func:`from_bag_message` also
reads the ``std_msgs/String`` JSON of bags recorded before the typed message.
"""
from __future__ import annotations

import json
import math
import re

NAN = float('nan')
_INT = re.compile(r'^-?\d+$')
# typed fields of the message that come from the bridge settings
BRIDGE_KEYS = ('mode', 'seed', 'trial_seed', 'resets', 'control_period', 'image_width',
               'image_height', 'trial_start_ns')


def _text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if value is None:
        return 'null'
    if isinstance(value, float):
        return repr(value)
    if hasattr(value, 'item'):              # numpy scalar
        return _text(value.item())
    return str(value)


def _value(text: str):
    if text == 'true':
        return True
    if text == 'false':
        return False
    if text == 'null':
        return None
    if text == '[]':
        return []
    if text == '{}':
        return {}
    if _INT.match(text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def flatten(tree, prefix: str = '') -> list:
    """Nested dicts and lists -> [(dotted key, text)], list items keyed by index."""
    out = []
    if isinstance(tree, dict):
        if not tree and prefix:
            return [(prefix, '{}')]
        for key, value in tree.items():
            out += flatten(value, f'{prefix}.{key}' if prefix else str(key))
    elif isinstance(tree, (list, tuple)) or (hasattr(tree, 'tolist')
                                             and getattr(tree, 'ndim', 0) > 0):
        items = list(tree.tolist() if hasattr(tree, 'tolist') else tree)
        if not items:
            return [(prefix, '[]')]
        for i, value in enumerate(items):
            out += flatten(value, f'{prefix}.{i}')
    else:
        out.append((prefix, _text(tree)))
    return out


def unflatten(pairs) -> dict:
    """Inverse of :func:`flatten`: nodes whose keys are 0..n-1 become lists."""
    root: dict = {}
    for key, text in pairs:
        parts = key.split('.')
        node = root
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = _value(text)

    def lists(node):
        if not isinstance(node, dict):
            return node
        node = {k: lists(v) for k, v in node.items()}
        if node and all(_INT.match(k) for k in node) and sorted(int(k) for k in node) == list(
                range(len(node))):
            return [node[str(i)] for i in range(len(node))]
        return node
    return lists(root)


def _point(msg_point, values):
    values = list(values) + [0.0] * (3 - len(values))
    msg_point.x, msg_point.y, msg_point.z = (float(v) for v in values[:3])


def _nan_point(msg_point):
    msg_point.x = msg_point.y = msg_point.z = NAN


def _objects(description: dict):
    objects = description.get('objects')
    if not isinstance(objects, list) or not all(
            isinstance(o, dict) and {'name', 'category', 'center', 'size'} <= set(o)
            and set(o) <= {'name', 'category', 'center', 'size'} for o in objects):
        return None
    return objects


_LANDMARK_KEYS = {'name', 'behaviour', 'point', 'width', 'heading', 'face', 'stop', 'turn_to'}


def _landmarks(description: dict):
    route = description.get('route')
    marks = route.get('landmarks') if isinstance(route, dict) else None
    if not isinstance(marks, list) or not all(
            isinstance(m, dict) and {'name', 'behaviour', 'heading'} <= set(m)
            and set(m) <= _LANDMARK_KEYS for m in marks):
        return None
    return marks


def to_message(description: dict, bridge: dict, stamp=None):
    """``describe()`` + bridge settings -> sensorimotor_interfaces/WorldInfo.

    ``stamp`` defaults to the trial start (``bridge['trial_start_ns']``).
    """
    from diagnostic_msgs.msg import KeyValue
    from sensorimotor_interfaces.msg import RouteLandmark, WorldInfo, WorldObject
    from sensorimotor_common.conversions import ns_to_stamp
    msg = WorldInfo()
    start_ns = int(bridge.get('trial_start_ns', 0))
    msg.header.stamp = stamp if stamp is not None else ns_to_stamp(start_ns)
    msg.header.frame_id = 'world'
    msg.world = str(description.get('world', ''))
    msg.seed = int(bridge.get('seed', description.get('seed', 0)))
    msg.trial_seed = int(bridge.get('trial_seed', msg.seed))
    msg.resets = int(bridge.get('resets', 0))
    msg.mode = str(bridge.get('mode', ''))
    msg.control_period = float(bridge.get('control_period',
                                          description.get('control_period', NAN)))
    msg.physics_rate = float(description.get('physics_rate', NAN))
    msg.image_width = int(bridge.get('image_width', 0))
    msg.image_height = int(bridge.get('image_height', 0))
    start = (description.get('robot') or {}).get('start_pose') if isinstance(
        description.get('robot'), dict) else None
    if isinstance(start, (list, tuple)) and len(start) == 3:
        msg.start_pose.x, msg.start_pose.y, msg.start_pose.theta = (float(v) for v in start)
    else:
        msg.start_pose.x = msg.start_pose.y = msg.start_pose.theta = NAN
    rest = dict(description)
    rest.pop('world', None)
    objects = _objects(description)
    if objects is not None:
        rest.pop('objects')
        for o in objects:
            w = WorldObject(name=str(o['name']), category=str(o['category']))
            _point(w.center, o['center'])
            w.size.x, w.size.y, w.size.z = (float(v) for v in o['size'])
            msg.objects.append(w)
    marks = _landmarks(description)
    if marks is not None:
        rest['route'] = {k: v for k, v in description['route'].items() if k != 'landmarks'}
        for m in marks:
            lm = RouteLandmark(name=str(m['name']), behaviour=str(m['behaviour']),
                               heading=float(m['heading']),
                               width=float(m.get('width', NAN)),
                               turn_to=float(m.get('turn_to', NAN)))
            _point(lm.point, m['point']) if 'point' in m else _nan_point(lm.point)
            _point(lm.stop, m['stop']) if 'stop' in m else _nan_point(lm.stop)
            if 'face' in m:
                lm.face_axis, lm.face = str(m['face'][0]), float(m['face'][1])
            else:
                lm.face_axis, lm.face = '', NAN
            msg.route.append(lm)
    msg.figures = [KeyValue(key=k, value=v) for k, v in flatten(rest)]
    return msg


def _landmark_dict(lm) -> dict:
    out = {'name': lm.name, 'behaviour': lm.behaviour}
    if not math.isnan(lm.point.x):
        out['point'] = [lm.point.x, lm.point.y]
    if not math.isnan(lm.width):
        out['width'] = lm.width
    if lm.face_axis:
        out['face'] = [lm.face_axis, lm.face]
    if not math.isnan(lm.stop.x):
        out['stop'] = [lm.stop.x, lm.stop.y]
    out['heading'] = lm.heading
    if not math.isnan(lm.turn_to):
        out['turn_to'] = lm.turn_to
    return out


def to_description(msg) -> dict:
    """sensorimotor_interfaces/WorldInfo -> the ``describe()`` dict plus ``bridge``."""
    from sensorimotor_common.conversions import stamp_to_ns
    out = unflatten((kv.key, kv.value) for kv in msg.figures)
    if msg.world:
        out['world'] = msg.world
    if msg.objects:
        out['objects'] = [{'name': o.name, 'category': o.category,
                           'center': [o.center.x, o.center.y, o.center.z],
                           'size': [o.size.x, o.size.y, o.size.z]} for o in msg.objects]
    if msg.route:
        out.setdefault('route', {})['landmarks'] = [_landmark_dict(lm) for lm in msg.route]
    out['bridge'] = {'mode': msg.mode, 'seed': msg.seed, 'trial_seed': msg.trial_seed,
                     'resets': msg.resets, 'control_period': msg.control_period,
                     'image_width': msg.image_width, 'image_height': msg.image_height,
                     'trial_start_ns': stamp_to_ns(msg.header.stamp)}
    return out


def from_bag_message(msg) -> dict:
    """A recorded ``/sim/world_info`` (WorldInfo, or the std_msgs/String JSON of bags
    recorded before the typed message) -> the description dict."""
    if hasattr(msg, 'figures'):
        return to_description(msg)
    try:
        data = json.loads(msg.data)
    except (AttributeError, ValueError) as exc:
        raise ValueError(f'world info is neither WorldInfo nor JSON text: {exc}') from None
    if not isinstance(data, dict):
        raise ValueError('world info JSON is not an object')
    return data
