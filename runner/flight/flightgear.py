"""JSBSim's own FlightGear output (``FGOutputFG``): FGNetFDM packets over UDP, switched on for a run.

``sortie run --flightgear [HOST:]PORT`` adds an ``<output type="FLIGHTGEAR">`` directive to the
run's JSBSim instance; FlightGear started with ``--fdm=null --native-fdm=socket,in,60,,PORT,udp``
draws the flight (docs/flightgear.md).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 5550


def flightgear_output_xml(host: str, port: int, rate_hz: float) -> str:
    """The JSBSim output directive that sends FGNetFDM packets to ``host:port`` at ``rate_hz`` [Hz]."""
    return (f'<?xml version="1.0"?>\n<output name={quoteattr(host)} type="FLIGHTGEAR" port="{int(port)}" '
            f'protocol="UDP" rate="{rate_hz:.12g}"/>\n')


def send_to_flightgear(fdm, host: str, port: int, rate_hz: float) -> None:
    """Switch on FlightGear output for ``fdm`` (a loaded model): JSBSim's directive, then its outputs.

    JSBSim keeps outputs off until ``enable_output`` (sortie turns the model's own off when it
    loads it, :func:`sortie.runner.flight.fdm.create_fdm`); a trim switches them off while it
    iterates and on again after.

    Raises
    ------
    OSError
        JSBSim did not accept the directive (a host name it cannot resolve).
    """
    with tempfile.TemporaryDirectory(prefix="sortie-flightgear-") as folder:
        path = Path(folder) / "flightgear.xml"
        path.write_text(flightgear_output_xml(host, port, rate_hz), encoding="utf-8")
        if not fdm.set_output_directive(str(path)):
            raise OSError(f"JSBSim could not set up FlightGear output to {host}:{port}")
    fdm.enable_output()
