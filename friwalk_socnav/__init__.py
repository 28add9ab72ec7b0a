"""FriWalk socially-aware navigation: opinion dynamics and oval limit cycles (ROS 2 Jazzy)."""
from importlib import metadata


def installed_version(distribution='friwalk_socnav'):
    """Return the installed version of a distribution ('unknown' when it is not installed)."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return 'unknown'
