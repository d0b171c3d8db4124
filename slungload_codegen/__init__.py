"""slungload_codegen: derived, generated and tested code for the slung-load control framework
of Pereira & Dimarogonas (two aerial vehicles, one point-mass load).

>>> import slungload_codegen as slc
>>> P = slc.Params()
>>> k = slc.load_kernels("numpy")
>>> x = k.state_transform(slc.paper_initial_state(P), P)
>>> round(float(x[slc.layout.X.theta]) * 180 / 3.141592653589793, 2)   # theta(0) in degrees
20.63
"""

from . import errors, trajectories
from .control import AttitudeController, Controller, FunctionController, PaperController, controller, paper_initial_state
from .errors import (
    CompilerError,
    DomainError,
    DTypeError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    AttitudeLawError,
    SingularTransformError,
    SlungloadError,
)
from .kernels import Kernels, load_kernels
from .linearize import Linearization, linearize, linearize_along, linearize_plant
from .params import GAIN_NAMES, PARAM_NAMES, Gains, Params
from .mujoco_plant import MujocoPlant, Quadrotor
from .plant import Plant, gust
from .results import AttitudeSimulationResult, BatchResult, BatchSummary, SimulationResult, Status, StatusCode
from .simulation import simulate, simulate_batch
from .sweeps import SweepResult, sweep
from .validate import check_state, project

__all__ = [
    "Params",
    "Gains",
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
    "gust",
    "simulate_batch",
    "sweep",
    "SweepResult",
    "BatchResult",
    "BatchSummary",
    "project",
    "SimulationResult",
    "AttitudeSimulationResult",
    "Status",
    "StatusCode",
    "trajectories",
    "errors",
    "SlungloadError",
    "ShapeError",
    "DTypeError",
    "NonFiniteError",
    "ParameterError",
    "DomainError",
    "SingularTransformError",
    "AttitudeLawError",
    "CompilerError",
]
__version__ = "0.1.0"
