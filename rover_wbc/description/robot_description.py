"""The robot description: one geometry and the one URDF generated from it."""

from __future__ import annotations

from pathlib import Path

from rover_wbc.description.rover_geometry import RoverGeometry
from rover_wbc.description.urdf_builder import build_urdf
from rover_wbc.exceptions import ConfigError

DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'robot_description.yaml'
"""``config/robot_description.yaml`` of a source checkout (may not exist when installed)."""


class RobotDescription:
    """A rover geometry together with the URDF generated from it.

    The controller (pinocchio) and the simulator (MuJoCo) both load
    :attr:`urdf_xml`, so their models cannot drift apart.

    Attributes:
        geometry: The platform, wheel and arm mounting parameters.
        urdf_xml: The URDF document, a string.
    """

    __slots__ = ('_geometry', '_urdf_xml')

    def __init__(self, geometry: RoverGeometry) -> None:
        """Generate the URDF of ``geometry``.

        Raises:
            ConfigError: If ``geometry`` is not a :class:`RoverGeometry`.
        """
        if not isinstance(geometry, RoverGeometry):
            raise ConfigError(
                f'geometry: expected a RoverGeometry, got {type(geometry).__name__}'
            )
        self._geometry = geometry
        self._urdf_xml = build_urdf(geometry)

    @property
    def geometry(self) -> RoverGeometry:
        """The geometry this description was generated from."""
        return self._geometry

    @property
    def urdf_xml(self) -> str:
        """The URDF document (pinocchio ignores its ``<mujoco>`` block)."""
        return self._urdf_xml

    @classmethod
    def default(cls) -> RobotDescription:
        """Return the description with the default geometry (``RoverGeometry()``)."""
        return cls(RoverGeometry())

    @classmethod
    def from_yaml(cls, path) -> RobotDescription:
        """Return the description of the geometry in the YAML file ``path``.

        Raises:
            ConfigError: If the file cannot be read or holds an invalid geometry.
        """
        return cls(RoverGeometry.from_yaml(path))

    def write_urdf(self, path) -> Path:
        """Write :attr:`urdf_xml` to ``path`` and return the path.

        Raises:
            ConfigError: If the file cannot be written.
        """
        path = Path(path)
        try:
            path.write_text(self._urdf_xml, encoding='utf-8')
        except OSError as exc:
            raise ConfigError(f'{path}: cannot write URDF: {exc}') from exc
        return path

    def __repr__(self) -> str:
        """Return a short representation."""
        return f'RobotDescription({self._geometry!r})'
