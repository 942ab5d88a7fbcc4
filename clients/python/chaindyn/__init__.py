"""chaindyn: a Python client of the chaindyn robot dynamics service.

    import chaindyn
    c = chaindyn.Client("http://127.0.0.1:8080")
    tau = c.inverse_dynamics("mr_example", q, qd, qdd, gravity=[0, 0, -9.8])

Standard library + numpy (CBOR through cbor2 when it is installed). Conventions are the
server's: SI units, radians, twists and wrenches angular part first.
"""
from ._http import HAVE_CBOR, ProblemError
from .client import BiasForces, Client, IKResult
from .simulation import Simulation

__version__ = "0.1.0"
__all__ = ["Client", "ProblemError", "Simulation", "BiasForces", "IKResult", "HAVE_CBOR", "__version__"]
