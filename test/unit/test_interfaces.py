"""The interface package (sensorimotor_interfaces): generated Python classes, constants, CDR
round trips, every field's comment, and bag schemas that a reader outside the package decodes.
No ROS graph: rclpy's serializer only."""
import math
import os
from pathlib import Path
import re

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from sensorimotor_common import bags
from sensorimotor_interfaces.msg import (ArmGuidance, ArmPrediction, MuscleCommand,
                                         MuscleStates, Sdr)

ROOT = Path(__file__).resolve().parents[2]
MSG_DIR = ROOT / 'sensorimotor_interfaces' / 'msg'
MUSCLES = ['biceps_brevis', 'biceps_longus', 'triceps']


def _stamped(msg, sec=12, nanosec=340_000_000, frame='world'):
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id = frame
    return msg


def examples():
    """One filled message of each type of the package, keyed by 'pkg/msg/Type'."""
    sdr = _stamped(Sdr(width=1024, active=[3, 17, 900]))
    states = _stamped(MuscleStates(
        name=MUSCLES, motor_position=[0.01, -0.002, 0.0], motor_velocity=[0.0, 0.1, -0.1],
        spring_elongation=[0.004, 0.005, 0.001], force=[12.5, 20.0, 0.0],
        setpoint=[0.01, 20.0, 0.0],
        control_mode=[MuscleStates.POSITION, MuscleStates.FORCE, MuscleStates.POSITION]))
    command = _stamped(MuscleCommand(name=['biceps_longus'],
                                     control_mode=[MuscleCommand.POSITION], setpoint=[0.012]))
    guidance = _stamped(ArmGuidance(hand_active=True, knob_command=0.7))
    guidance.hand_target.x, guidance.hand_target.y, guidance.hand_target.z = 0.3, -0.1, 0.45
    prediction = _stamped(ArmPrediction(
        field='elbow', period=0.02, steps=list(range(1, 11)),
        value=[float('nan')] + [0.1 * k for k in range(1, 10)], mean3=[0.5] * 10,
        median5=[0.25] * 10, median5_delay_steps=2, anomaly=0.125, learning=True,
        recall=False))
    return {
        'sensorimotor_interfaces/msg/Sdr': sdr,
        'sensorimotor_interfaces/msg/MuscleStates': states,
        'sensorimotor_interfaces/msg/MuscleCommand': command,
        'sensorimotor_interfaces/msg/ArmGuidance': guidance,
        'sensorimotor_interfaces/msg/ArmPrediction': prediction,
    }


def same(a, b):
    """Field-by-field equality that takes NaN == NaN (ArmPrediction's 'none yet')."""
    if hasattr(a, 'get_fields_and_field_types'):
        return type(a) is type(b) and all(
            same(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types())
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if isinstance(a, (list, tuple)) or hasattr(a, 'tolist'):
        a, b = list(a), list(b)
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


def test_every_msg_file_is_built_and_listed():
    """Each msg/*.msg is in CMakeLists.txt's list and importable (the one-line rule)."""
    import sensorimotor_interfaces.msg as generated
    cmake = (ROOT / 'sensorimotor_interfaces' / 'CMakeLists.txt').read_text()
    names = sorted(p.stem for p in MSG_DIR.glob('*.msg'))
    assert names, 'no .msg files found'
    for name in names:
        assert f'"msg/{name}.msg"' in cmake, f'{name}.msg is not listed in CMakeLists.txt'
        assert hasattr(generated, name), f'{name} was not generated'
    assert set(examples()) <= {f'sensorimotor_interfaces/msg/{n}' for n in names}
    import sensorimotor_interfaces.srv as services
    for path in sorted((MSG_DIR.parent / 'srv').glob('*.srv')):
        assert f'"srv/{path.name}"' in cmake, f'{path.name} is not listed in CMakeLists.txt'
        assert hasattr(services, path.stem), f'{path.stem} was not generated'


def test_string_constants_keep_no_comment():
    from sensorimotor_interfaces.msg import WorldInfo
    assert (WorldInfo.MODE_LOCKSTEP, WorldInfo.MODE_REALTIME) == ('lockstep', 'realtime')


def test_generated_fields_and_constants():
    assert Sdr.get_fields_and_field_types() == {
        'header': 'std_msgs/Header', 'width': 'uint32', 'active': 'sequence<uint32>'}
    assert (MuscleCommand.POSITION, MuscleCommand.FORCE) == (0, 1)
    assert (MuscleStates.POSITION, MuscleStates.FORCE) == (0, 1)
    assert ArmGuidance.get_fields_and_field_types()['hand_target'] == 'geometry_msgs/Point'
    assert list(ArmPrediction.get_fields_and_field_types()) == [
        'header', 'field', 'period', 'steps', 'value', 'mean3', 'median5',
        'median5_delay_steps', 'anomaly', 'learning', 'recall']


@pytest.mark.parametrize('msg_type', sorted(examples()))
def test_cdr_round_trip(msg_type):
    msg = examples()[msg_type]
    back = deserialize_message(serialize_message(msg), type(msg))
    assert same(msg, back)


def test_every_field_has_a_comment():
    """Field comments state units (or what the field is): no bare field line in msg/, srv/."""
    paths = list(MSG_DIR.glob('*.msg')) + list(MSG_DIR.parent.glob('srv/*.srv'))
    for path in paths:
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if line.strip() and not line.lstrip().startswith('#') and line.strip() != '---':
                assert re.search(r'\s#\s*\S', line), f'{path.name}:{number} has no comment'


def test_bag_schemas_carry_the_definitions(tmp_path):
    """A bag of every type: the mcap reader (a tool outside the package) decodes it from the
    schemas alone, and the hashes in metadata.yaml are the installed RIHS01 hashes."""
    msgs = examples()
    out = tmp_path / 'bag'
    with bags.BagWriter(str(out)) as writer:
        for i, (msg_type, msg) in enumerate(sorted(msgs.items())):
            topic = '/' + msg_type.rsplit('/', 1)[1].lower()
            writer.add_topic(topic, msg_type, 'reliable')
            writer.write(topic, 1_000 + i, serialize_message(msg))
    (mcap_file,) = bags.bag_files(str(out))
    with open(mcap_file, 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        schemas = {s.name: s.data.decode() for s in reader.get_summary().schemas.values()}
        decoded = {sch.name: dec for sch, _, _, dec in reader.iter_decoded_messages()}
    assert set(schemas) == set(msgs)
    assert 'uint8 FORCE=1' in schemas['sensorimotor_interfaces/msg/MuscleCommand']
    assert 'MSG: std_msgs/Header' in schemas['sensorimotor_interfaces/msg/Sdr']
    assert list(decoded['sensorimotor_interfaces/msg/Sdr'].active) == [3, 17, 900]
    assert decoded['sensorimotor_interfaces/msg/ArmGuidance'].hand_target.z == 0.45
    prediction = decoded['sensorimotor_interfaces/msg/ArmPrediction']
    assert math.isnan(prediction.value[0]) and prediction.median5_delay_steps == 2
    meta = bags.read_metadata(str(out))
    hashes = {t['topic_metadata']['type']: t['topic_metadata']['type_description_hash']
              for t in meta['topics_with_message_count']}
    for msg_type in msgs:
        assert hashes[msg_type] == bags.type_hash(msg_type)
        assert hashes[msg_type].startswith('RIHS01_')
    assert os.path.isfile(mcap_file)
