"""Optional MCAP recording of the node's inputs, commands and state.

The file is what ``ros2 bag record -s mcap`` writes and what ``ros2 bag
info/play`` and Foxglove read: profile ``ros2``, every message serialized
as ROS 2 CDR (``rclpy.serialization.serialize_message``), channels with
``message_encoding='cdr'``, schemas with ``encoding='ros2msg'`` holding the
message's .msg text followed by the text of every message type it uses,
each after a line of 80 ``=`` and ``MSG: <package>/<Type>`` (the
concatenation rosbag2 uses).

Recording runs in the control thread (no extra Python thread: it would hold
the GIL for up to the 5 ms switch interval at a time); each record costs one
serialization and an append to the current chunk. Chunks are written
uncompressed by default to keep the per-cycle cost flat; lz4 and zstd
(``recording.compression``) trade CPU time for file size.
"""

from __future__ import annotations

import os
import re

from ament_index_python.packages import get_package_share_directory
from mcap.writer import CompressionType, Writer
from rclpy.serialization import serialize_message

from rover_wbc.exceptions import ConfigError

PRIMITIVE_TYPES = frozenset(
    (
        'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
        'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
    )
)
SEPARATOR = '=' * 80
_ARRAY_SUFFIX = re.compile(r'\[[^\]]*\]$')
_BOUND_SUFFIX = re.compile(r'<=\d+$')
COMPRESSIONS = {
    'none': CompressionType.NONE,
    'lz4': CompressionType.LZ4,
    'zstd': CompressionType.ZSTD,
}


def type_name(msg_type) -> str:
    """Return the ROS type name 'package/msg/Type' of a generated message class."""
    module = msg_type.__module__.split('.')
    return f'{module[0]}/msg/{msg_type.__name__}'


def _msg_text(package: str, name: str) -> str:
    path = os.path.join(get_package_share_directory(package), 'msg', f'{name}.msg')
    try:
        with open(path, encoding='utf-8') as f:
            return f.read()
    except OSError as exc:
        raise ConfigError(f'message definition {package}/{name} not found at {path}') from exc


def _field_types(text: str, package: str) -> list[tuple[str, str]]:
    """Return the (package, Type) of every non-primitive field type in a .msg text."""
    out = []
    for raw in text.splitlines():
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2 or '=' in tokens[1]:
            continue  # a constant such as `uint8 MODE_TORQUE=0`
        base = _BOUND_SUFFIX.sub('', _ARRAY_SUFFIX.sub('', tokens[0]))
        if base in PRIMITIVE_TYPES:
            continue
        if '/' in base:
            parts = base.split('/')
            out.append((parts[0], parts[-1]))
        else:
            out.append((package, base))
    return out


def message_definition(full_type: str) -> str:
    """Return the ros2msg schema text of ``full_type`` ('package/msg/Type') with dependencies.

    Raises:
        ConfigError: If a .msg file cannot be found.
    """
    package, _, name = full_type.split('/')
    main = _msg_text(package, name)
    seen: set[tuple[str, str]] = set()
    parts = [main.rstrip('\n')]
    stack = list(reversed(_field_types(main, package)))
    while stack:
        dep = stack.pop()
        if dep in seen:
            continue
        seen.add(dep)
        text = _msg_text(*dep)
        parts.append(f'{SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{text.rstrip(chr(10))}')
        stack.extend(reversed(_field_types(text, dep[0])))
    return '\n'.join(parts) + '\n'


class McapRecorder:
    """Write ROS messages of declared topics to an MCAP file.

    Args:
        path: Output file; its folder must exist. An existing file is replaced.
        topics: Topic name -> message class, the channels to create.
        compression: 'none', 'lz4' or 'zstd' chunk compression.
        chunk_size: Bytes per chunk before it is written.

    Raises:
        ConfigError: On an unknown compression or an unwritable path.
    """

    def __init__(
        self,
        path: str,
        topics: dict,
        compression: str = 'none',
        chunk_size: int = 1 << 20,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ConfigError(
                f'recording.compression must be one of {sorted(COMPRESSIONS)}, got {compression!r}'
            )
        try:
            self._stream = open(path, 'wb')  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise ConfigError(f'recording.path {path!r} cannot be written: {exc}') from exc
        self.path = path
        self._writer = Writer(
            self._stream, chunk_size=int(chunk_size), compression=COMPRESSIONS[compression]
        )
        self._writer.start(profile='ros2', library='rover_wbc wbc_node')
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        schemas: dict[str, int] = {}
        for topic, msg_type in topics.items():
            full = type_name(msg_type)
            if full not in schemas:
                schemas[full] = self._writer.register_schema(
                    name=full, encoding='ros2msg', data=message_definition(full).encode()
                )
            self._channels[topic] = self._writer.register_channel(
                topic=topic,
                message_encoding='cdr',
                schema_id=schemas[full],
                metadata={'offered_qos_profiles': ''},
            )
            self._sequence[topic] = 0
        self.messages = 0
        self._closed = False

    @property
    def topics(self) -> tuple[str, ...]:
        """The recorded topic names."""
        return tuple(self._channels)

    def write(self, topic: str, msg, log_time_ns: int) -> None:
        """Append ``msg`` on ``topic`` with receive/log time ``log_time_ns`` (ns).

        Raises:
            KeyError: If ``topic`` was not declared.
        """
        if self._closed:
            return
        channel = self._channels[topic]
        seq = self._sequence[topic]
        self._sequence[topic] = seq + 1
        self._writer.add_message(
            channel_id=channel,
            log_time=int(log_time_ns),
            data=serialize_message(msg),
            publish_time=int(log_time_ns),
            sequence=seq,
        )
        self.messages += 1

    def close(self) -> None:
        """Finish the file (summary, index) and close it; later writes are ignored."""
        if self._closed:
            return
        self._closed = True
        self._writer.finish()
        self._stream.close()
