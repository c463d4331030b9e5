"""Every rover_wbc_msgs type round-trips through a real rclpy publisher and subscriber.

Each message is filled field by field with distinct, non-default values
(found by introspection, so a field added later is covered automatically),
published over Fast DDS and compared field by field on receipt. Service
request and response types are round-tripped through CDR serialization.
"""

import array
import importlib
import os
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy', reason='rclpy not importable: run scripts/setup_env.sh')
msg_pkg = pytest.importorskip(
    'rover_wbc_msgs.msg', reason='rover_wbc_msgs not built: run scripts/setup_env.sh'
)
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

MSG_NAMES = sorted(
    f[:-4] for f in os.listdir(os.path.join(os.path.dirname(__file__), '..', '..',
                                            'rover_wbc_msgs', 'msg'))
    if f.endswith('.msg')
)
SRV_NAMES = sorted(
    f[:-4] for f in os.listdir(os.path.join(os.path.dirname(__file__), '..', '..',
                                            'rover_wbc_msgs', 'srv'))
    if f.endswith('.srv')
)

_INT_TYPES = {'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64',
              'octet', 'byte', 'char'}


def _scalar(type_name: str, seed: int):
    if type_name in ('double', 'float', 'float64', 'float32'):
        return 0.5 + seed
    if type_name == 'boolean':
        return seed % 2 == 1
    if type_name == 'string':
        return f'value_{seed}'
    if type_name in _INT_TYPES:
        return 1 + seed % 100
    raise AssertionError(f'unhandled scalar type {type_name}')


def _message_class(type_name: str):
    pkg, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def fill(msg, seed: int = 1):
    """Set every field of msg to a distinct non-default value; return msg."""
    for k, (field, type_name) in enumerate(msg.get_fields_and_field_types().items()):
        s = seed * 7 + k
        if type_name.startswith('sequence<') or '[' in type_name:
            if type_name.startswith('sequence<'):
                inner = type_name[len('sequence<'):-1].split(',')[0]
                size = 2
            else:
                inner, rest = type_name.split('[', 1)
                size = int(rest.rstrip(']')) if rest.rstrip(']') else 2
            if '/' in inner:
                values = [fill(_message_class(inner)(), s + j) for j in range(size)]
            else:
                values = [_scalar(inner, s + j) for j in range(size)]
            setattr(msg, field, values)
        elif '/' in type_name:
            setattr(msg, field, fill(_message_class(type_name)(), s))
        else:
            setattr(msg, field, _scalar(type_name, s))
    return msg


def assert_equal(a, b, path='msg'):
    """Compare two messages field by field, naming the first differing field."""
    if hasattr(a, 'get_fields_and_field_types'):
        for field in a.get_fields_and_field_types():
            assert_equal(getattr(a, field), getattr(b, field), f'{path}.{field}')
        return
    if isinstance(a, (list, tuple, array.array, np.ndarray)):
        a_list, b_list = list(a), list(b)
        assert len(a_list) == len(b_list), f'{path}: length {len(a_list)} != {len(b_list)}'
        for i, (x, y) in enumerate(zip(a_list, b_list)):
            assert_equal(x, y, f'{path}[{i}]')
        return
    assert a == b, f'{path}: sent {a!r}, received {b!r}'


@pytest.fixture(scope='module')
def node():
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    context = rclpy.context.Context()
    rclpy.init(context=context)
    n = rclpy.create_node('msg_roundtrip_test', context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(n)
    yield n, executor
    executor.shutdown()
    n.destroy_node()
    rclpy.shutdown(context=context)


def test_every_message_file_is_generated():
    assert MSG_NAMES, 'no .msg files found'
    for name in MSG_NAMES:
        assert hasattr(msg_pkg, name), f'rover_wbc_msgs.msg.{name} was not generated'


@pytest.mark.parametrize('name', MSG_NAMES)
def test_message_roundtrip_over_dds(node, name):
    n, executor = node
    cls = getattr(msg_pkg, name)
    sent = fill(cls())
    assert sent != cls(), 'filling left the message at its defaults'
    received = []
    topic = f'roundtrip_{name.lower()}'
    qos = rclpy.qos.QoSProfile(depth=10, reliability=rclpy.qos.ReliabilityPolicy.RELIABLE)
    sub = n.create_subscription(cls, topic, received.append, qos)
    pub = n.create_publisher(cls, topic, qos)
    try:
        deadline = time.monotonic() + 10.0
        while not received and time.monotonic() < deadline:
            pub.publish(sent)
            executor.spin_once(timeout_sec=0.05)
        assert received, f'{name} was not received within 10 s'
        assert_equal(sent, received[0], name)
    finally:
        n.destroy_publisher(pub)
        n.destroy_subscription(sub)


@pytest.mark.parametrize('name', SRV_NAMES)
def test_service_types_roundtrip_serialization(name):
    srv = getattr(importlib.import_module('rover_wbc_msgs.srv'), name)
    for part in (srv.Request, srv.Response):
        sent = fill(part())
        received = deserialize_message(serialize_message(sent), part)
        assert_equal(sent, received, f'{name}.{part.__name__}')


def test_fill_and_compare_detect_a_difference():
    """The comparison used above really fails on a changed field."""
    a = fill(msg_pkg.ControllerState())
    b = fill(msg_pkg.ControllerState())
    b.velocity_error[3] += 1.0
    with pytest.raises(AssertionError, match='velocity_error'):
        assert_equal(a, b)
