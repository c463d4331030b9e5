"""Where the shipped configuration files are: the source tree, else the installed share/."""

from __future__ import annotations

from pathlib import Path

from rover_wbc.exceptions import ConfigError

SOURCE_CONFIG = Path(__file__).resolve().parents[1] / 'config'
"""config/ of a source checkout (absent in an install)."""


def config_path(name: str) -> Path:
    """Return the path of ``config/<name>``: source checkout first, then share/rover_wbc/config.

    Raises:
        ConfigError: If the file is found in neither place.
    """
    candidates = [SOURCE_CONFIG / name]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory('rover_wbc')) / 'config' / name)
    except Exception:  # noqa: BLE001 - ament index absent or package not installed
        pass
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError(f'config file {name!r} not found (looked in {[str(c) for c in candidates]})')
