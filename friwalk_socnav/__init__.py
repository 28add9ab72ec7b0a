"""FriWalk socially-aware navigation: opinion dynamics and oval limit cycles (ROS 2 Jazzy)."""


def installed_version(distribution='friwalk_socnav'):
    """Return the installed version of a distribution ('unknown' when it is not installed)."""
    from importlib import metadata
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return 'unknown'
