"""Type stubs of bpm_design. SI units everywhere (m, Pa gauge, N, kg, s); the unit is in each
name. Array arguments broadcast as in NumPy; a scalar result is a float."""

from __future__ import annotations

import os
from typing import Any, Iterable, Literal, Mapping, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
ArrayLike = npt.ArrayLike
Model = Literal["chou-hannaford", "tsagarakis-caldwell", "tondu-lopez", "force-based"]
MotionName = Literal["contracting", "stretching", "frictionless"]
Errors = Literal["raise", "nan"]

MODELS: tuple[str, str, str, str]

class BpmError(Exception): ...
class InputError(BpmError, ValueError): ...

class SpecError(InputError):
    file: str
    line: int
    column: int
    message: str
    def __init__(
        self, text: str, file: str = ..., line: int = ..., column: int = ..., message: str = ...
    ) -> None: ...

class ModelError(InputError): ...

class OutputError(BpmError):
    is_input: bool
    def __init__(self, text: str, is_input: bool = ...) -> None: ...

class InternalError(BpmError, RuntimeError): ...

def set_threads(n: Optional[int] = None) -> None:
    """Worker threads (1 to 1024) of every parallel call; None: one per core."""

def threads() -> int:
    """Worker threads of the module's pool."""

class Muscle:
    """A braided pneumatic muscle (SI values)."""

    @staticmethod
    def prototype(code: str) -> Muscle:
        """Thesis prototype from its code, e.g. "n2_D1.9_E1.3_B2.0" (turns, D_o cm, end cm,
        bladder cm)."""
    @staticmethod
    def from_toml(path: PathLike) -> Muscle:
        """Read a muscle TOML file."""
    @staticmethod
    def from_toml_str(text: str, file: str = "<string>") -> Muscle:
        """Parse muscle TOML text."""
    @staticmethod
    def family(
        family: Union[PathLike, Muscle] = "doumit-pet",
        *,
        turns: float,
        d_o_m: float,
        end_diameter_m: float,
    ) -> Muscle:
        """Family member: turns n, original braid diameter d_o_m (m, at 20°), end fixture
        end_diameter_m (m)."""
    def to_toml(self, header: Optional[str] = None) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    @property
    def source(self) -> str: ...
    @property
    def turns(self) -> float:
        """Fibre turns n (dimensionless)."""
    @property
    def fibre_length_m(self) -> float:
        """Fibre length L_y, m."""
    @property
    def d_o_m(self) -> float:
        """Original braid diameter D_o at 20°, m."""
    @property
    def original_length_m(self) -> float:
        """Original braid length L_o at 20°, m."""
    @property
    def d90_m(self) -> float:
        """Braid diameter at 90°, m."""
    @property
    def end_diameter_m(self) -> float:
        """End fixture diameter d, m."""
    @property
    def cone_generator_m(self) -> float:
        """Cone generator L_z, m."""
    @property
    def band_count(self) -> float: ...
    @property
    def band_width_m(self) -> float: ...
    @property
    def braid_thickness_m(self) -> float: ...
    @property
    def fibre_modulus_pa(self) -> float: ...
    @property
    def friction_static(self) -> float: ...
    @property
    def friction_dynamic(self) -> float: ...
    @property
    def bladder_diameter_m(self) -> float: ...
    @property
    def bladder_thickness_m(self) -> float: ...
    @property
    def bladder_length_m(self) -> float: ...
    @property
    def jamming_angles_rad(self) -> tuple[float, float]: ...
    @property
    def angle_range_rad(self) -> tuple[float, float]: ...
    def length_range_m(self, model: Model = "force-based") -> tuple[float, float]:
        """(shortest, longest) length, m, at which `model` can be evaluated."""
    @overload
    def force(
        self,
        pressure_pa: float,
        length_m: float,
        model: Model = ...,
        motion: MotionName = ...,
        errors: Errors = ...,
    ) -> float: ...
    @overload
    def force(
        self,
        pressure_pa: ArrayLike,
        length_m: ArrayLike,
        model: Model = ...,
        motion: MotionName = ...,
        errors: Errors = ...,
    ) -> npt.NDArray[np.float64]:
        """Force, N, at gauge pressure pressure_pa (Pa) and length length_m (m)."""
    @overload
    def force(
        self,
        pressure_pa: ArrayLike,
        length_m: ArrayLike,
        model: Model = ...,
        motion: MotionName = ...,
        errors: Errors = ...,
        *,
        band: float,
    ) -> tuple[Any, Any, Any]:
        """(force, lo, hi), N: the force and its prediction band at level `band` (0.9: 90 %)."""
    def envelope(self, pressure_pa: ArrayLike, length_m: ArrayLike) -> Any:
        """None inside the validated envelope, else what lies outside (a list for arrays)."""
    @overload
    def stiffness(
        self,
        pressure_pa: float,
        length_m: float,
        n_g: float = 1.3,
        model: Literal["full", "cylindrical"] = "full",
        motion: MotionName = ...,
        errors: Errors = ...,
    ) -> float: ...
    @overload
    def stiffness(
        self,
        pressure_pa: ArrayLike,
        length_m: ArrayLike,
        n_g: float = 1.3,
        model: Literal["full", "cylindrical"] = "full",
        motion: MotionName = ...,
        errors: Errors = ...,
    ) -> npt.NDArray[np.float64]:
        """Sealed-muscle stiffness dF/dL, N/m, at gauge pressure (Pa) and length (m)."""
    def contraction(
        self,
        pressure_pa: ArrayLike,
        mass_kg: ArrayLike,
        deflated_length_m: Optional[ArrayLike] = None,
        model: Model = "force-based",
        errors: Errors = "raise",
        full_output: bool = False,
    ) -> Any:
        """Static contraction, m, lifting mass_kg (kg) at gauge pressure_pa (Pa) from
        deflated_length_m (m; default the length at 20°)."""
    def __eq__(self, other: object) -> bool: ...

class Design:
    name: str
    verdict: str
    feasible: bool
    summary: dict[str, Any]
    @property
    def candidates(self) -> Any:
        """Ranked candidates: DataFrame (pandas installed) or NumPy structured array; SI."""
    @property
    def pareto(self) -> Any: ...
    @property
    def misses(self) -> Any: ...
    @property
    def files(self) -> list[str]: ...
    def file(self, name: str) -> bytes: ...
    @property
    def report(self) -> str: ...
    def muscle(self, rank: int = 1) -> Muscle: ...
    @property
    def best(self) -> Optional[Muscle]: ...
    def write(self, dir: PathLike, force: bool = False) -> None:
        """Write the folder exactly as `bpm design --out DIR`."""

def design(
    spec: Union[PathLike, str, Mapping[str, Any]],
    muscle: Optional[PathLike] = None,
    as_frame: Optional[bool] = None,
) -> Design:
    """The design sweep of `bpm design` on a spec path, TOML text or dict."""

def validate(
    isometric: Any = None,
    concentric: Any = None,
    models: Optional[Iterable[str]] = None,
    muscle: Optional[Muscle] = None,
) -> dict[str, Any]:
    """`bpm validate --format json` as a dict (default: the thesis tables)."""

class Simulation(dict[str, npt.NDArray[Any]]):
    summary: dict[str, Any]
    def frame(self) -> Any: ...

def simulate(
    muscle: Muscle,
    supply_pa: float,
    mass_kg: float,
    inlet_area_m2: float,
    exhaust_area_m2: Optional[float] = None,
    area_basis: Literal["absolute", "gauge"] = "absolute",
    schedule: Optional[str] = None,
    duration_s: float = 10.0,
    n_g: float = 1.3,
    deflated_length_m: Optional[float] = None,
    friction_sharpness_s_per_m: Optional[float] = None,
    sample_interval_s: Optional[float] = None,
) -> Simulation:
    """`bpm simulate`: time series (SI arrays) and summary of a muscle lifting a mass."""

class Calibration:
    report: dict[str, Any]
    muscle: Muscle
    prototypes: dict[str, Muscle]
    params: dict[str, dict[str, Optional[float]]]
    rms_n: float
    start_rms_n: float
    warnings: list[str]
    residuals: dict[str, npt.NDArray[np.float64]]
    def std_error(self, name: str) -> Optional[float]: ...

def calibrate(
    data: Any,
    fit: Optional[Sequence[str]] = None,
    muscle: Optional[Muscle] = None,
    family: str = "braid",
) -> Calibration:
    """`bpm calibrate`: fit the force-based model to measured forces (path, CSV text,
    DataFrame or dict of columns); `family` "braid" or "tube" as `--family`."""
