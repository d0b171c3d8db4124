"""slungload_codegen: derived, generated and tested code for the slung-load control framework
of Pereira & Dimarogonas (two aerial vehicles, one point-mass load).

>>> import slungload_codegen as slc
>>> P = slc.Params()
>>> k = slc.load_kernels("numpy")
>>> x = k.state_transform(slc.paper_initial_state(P), P)
>>> round(float(x[slc.layout.X.theta]) * 180 / 3.141592653589793, 2)   # theta(0) in degrees
20.63
"""

from . import errors, layout
from .errors import (
    AttitudeLawError,
    CompilerError,
    DomainError,
    DTypeError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    SingularTransformError,
    SlungloadError,
    UnsafeFolderError,
)
from .kernels import validate
from .kernels.loader import Kernels, load_kernels
from .kernels.validate import check_state, project
from .params import GAIN_NAMES, PARAM_NAMES, Gains, Params, RejectionGains
from .sim import control, trajectories
from .sim.airframes import AIRFRAMES, Airframe, Quadrotor, airframe
from .sim.batch import simulate_batch
from .sim.control import Controller, FunctionController, controller
from .sim.laws import AttitudeController, PaperController, paper_initial_state
from .sim.linearize import Linearization, linearize, linearize_along, linearize_plant
from .sim.motors import Motors
from .sim.mujoco import MujocoPlant
from .sim.plant import Plant, gust
from .sim.results import AttitudeSimulationResult, BatchResult, BatchSummary, SimulationResult, Status, StatusCode
from .sim.simulate import simulate
from .sim.summary import RunSummary
from .sim.turbulence import Drag, Dryden
from .studies import sweeps
from .studies.sweeps import SweepResult, sweep
from .version import __version__

__all__ = [
    "Params",
    "Gains",
    "RejectionGains",
    "PARAM_NAMES",
    "GAIN_NAMES",
    "load_kernels",
    "Kernels",
    "check_state",
    "PaperController",
    "AttitudeController",
    "Controller",
    "FunctionController",
    "controller",
    "paper_initial_state",
    "simulate",
    "linearize",
    "linearize_plant",
    "linearize_along",
    "Linearization",
    "Plant",
    "MujocoPlant",
    "Quadrotor",
    "airframe",
    "Airframe",
    "AIRFRAMES",
    "gust",
    "Dryden",
    "Drag",
    "Motors",
    "simulate_batch",
    "sweep",
    "SweepResult",
    "BatchResult",
    "BatchSummary",
    "RunSummary",
    "project",
    "SimulationResult",
    "AttitudeSimulationResult",
    "Status",
    "StatusCode",
    "trajectories",
    "errors",
    "layout",
    "validate",
    "control",
    "sweeps",
    "__version__",
    "SlungloadError",
    "ShapeError",
    "DTypeError",
    "NonFiniteError",
    "ParameterError",
    "DomainError",
    "SingularTransformError",
    "AttitudeLawError",
    "CompilerError",
    "UnsafeFolderError",
]
