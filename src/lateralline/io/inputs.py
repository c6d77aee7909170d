"""``--input`` URLs to samples: the one entry point over every stream reader (:mod:`~lateralline.io.stream` CSV,
:mod:`~lateralline.io.ports` serial and UDP, :mod:`~lateralline.io.bags` ROS bags and MCAP)."""

from __future__ import annotations

from pathlib import Path

from ..errors import StreamError
from .stream import BAG_SUFFIXES, csv_samples, stream_lines

__all__ = ["open_stream", "is_bag"]


def is_bag(url):
    """True if ``--input url`` names a ROS bag or an MCAP file (by its suffix, or a directory with ``metadata.yaml``).

    Parameters
    ----------
    url : str
        The ``--input`` value.

    Returns
    -------
    bool
    """
    p = Path(url)
    return p.suffix.lower() in BAG_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").is_file())


def open_stream(url, n_sensors, topics=(), gyro_topic=None):
    """The samples of an ``--input`` URL (see the module docstring for the kinds).

    Parameters
    ----------
    url : str
        A file name, ``"-"``, ``serial:...``, ``udp://HOST:PORT`` or a bag.
    n_sensors : int
        Number of pressures N per sample.
    topics : sequence of str
        Bags only: one ``std_msgs/Float64MultiArray`` topic, or N
        ``sensor_msgs/FluidPressure`` topics in the sensors' order.
    gyro_topic : str, optional
        Bags only: a ``sensor_msgs/Imu`` topic whose ``angular_velocity.z``
        is the gyro rate.

    Returns
    -------
    tuple
        ``(description, iterator of Sample or Rejected)``; the description
        names the input in messages (``"serial port '/dev/ttyUSB0'"``).

    Raises
    ------
    StreamError
        If the URL or its options are malformed, or the input cannot be
        opened (raised on opening, or while iterating for a stream that
        breaks).
    """
    if url.startswith(("serial:", "udp:")):
        if topics or gyro_topic:
            raise StreamError(f"--topic and --gyro-topic are for bags; --input {url!r} carries CSV lines")
        from .ports import open_port

        return open_port(url, n_sensors)
    if is_bag(url) or topics or gyro_topic:
        from .bags import bag_samples

        return f"bag {url!r}", bag_samples(url, n_sensors, topics, gyro_topic)
    if url != "-" and not Path(url).is_file():
        raise StreamError(f"--input {url!r} is {'a directory' if Path(url).is_dir() else 'not a file'}")
    return ("standard input" if url == "-" else repr(url)), csv_samples(stream_lines(url), n_sensors)
