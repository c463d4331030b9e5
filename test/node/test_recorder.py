"""Unit tests of the MCAP recorder: schemas, CDR payloads, read back with mcap and rclpy."""

from mcap.reader import make_reader
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from rover_wbc.nodes.recorder import SEPARATOR, McapRecorder, message_definition, type_name
from rover_wbc_msgs.msg import ControllerState, WheelCommand


def test_type_name():
    assert type_name(JointState) == 'sensor_msgs/msg/JointState'
    assert type_name(ControllerState) == 'rover_wbc_msgs/msg/ControllerState'


def test_message_definition_has_every_dependency_once():
    text = message_definition('rover_wbc_msgs/msg/ControllerState')
    sections = text.split(SEPARATOR + '\n')
    assert 'float64[6] task_error' in sections[0]
    names = [s.splitlines()[0] for s in sections[1:]]
    assert names == sorted(set(names), key=names.index)  # no duplicates
    for dep in ('std_msgs/Header', 'builtin_interfaces/Time', 'geometry_msgs/Pose',
                'geometry_msgs/Point', 'geometry_msgs/Quaternion'):
        assert f'MSG: {dep}' in names


def test_recorded_file_reads_back(tmp_path):
    path = tmp_path / 'run.mcap'
    rec = McapRecorder(str(path), {'/joint_states': JointState, 'wheel_command': WheelCommand},
                       compression='zstd')
    sent = []
    for k in range(5):
        msg = JointState()
        msg.header.stamp.sec = k
        msg.name = ['a', 'b']
        msg.position = [k * 1.0, -k * 1.0]
        rec.write('/joint_states', msg, 1_000_000 * k)
        sent.append(msg)
    cmd = WheelCommand(mode=WheelCommand.MODE_VELOCITY, velocity=[1.0, 2.0, 3.0, 4.0])
    rec.write('wheel_command', cmd, 7_000_000)
    rec.close()
    rec.write('/joint_states', sent[0], 0)  # ignored after close
    with open(path, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 6
        got = []
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            if channel.topic == '/joint_states':
                assert schema.name == 'sensor_msgs/msg/JointState'
                got.append((message.log_time, deserialize_message(message.data, JointState)))
            else:
                assert deserialize_message(message.data, WheelCommand) == cmd
    assert [t for t, _ in got] == [1_000_000 * k for k in range(5)]
    assert [m for _, m in got] == sent
