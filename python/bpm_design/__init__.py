"""bpm_design: braided pneumatic (McKibben) muscle models and design, from Python.

The same library as the ``bpm`` command line (a native extension built from the bpm-design
crate), with NumPy arrays in and out:

>>> import numpy as np, bpm_design as bd
>>> m = bd.Muscle.prototype("n2_D1.9_E1.3_B2.0")
>>> m.force(np.array([100e3, 200e3]), 0.30)          # gauge Pa, m -> N
>>> r = bd.design("specs/thesis-concentric.toml")    # the sweep of `bpm design`
>>> r.candidates                                     # NumPy structured array (or DataFrame)

Units: SI everywhere (m, Pa, N, kg, s); every pressure that drives a force is **gauge** (above
the atmosphere). The unit is in each argument's and field's name (``pressure_pa``, ``length_m``).

Array functions broadcast their arguments as NumPy does and run in parallel in native threads
without holding the GIL (``set_threads(n)`` chooses how many). Errors are exceptions with the
CLI's messages: :class:`SpecError` (with ``file``, ``line``, ``column``), :class:`ModelError`,
:class:`InputError`, :class:`OutputError`, :class:`InternalError`; never a crash.
"""

from __future__ import annotations

import io
import json
import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._errors import (
    BpmError,
    InputError,
    InternalError,
    ModelError,
    OutputError,
    SpecError,
)

__version__ = _native.__version__

__all__ = [
    "Muscle",
    "Design",
    "Calibration",
    "Simulation",
    "design",
    "validate",
    "simulate",
    "calibrate",
    "set_threads",
    "threads",
    "MODELS",
    "BpmError",
    "InputError",
    "SpecError",
    "ModelError",
    "OutputError",
    "InternalError",
]

#: The static force models (the ids of ``bpm validate --model``).
MODELS = ("chou-hannaford", "tsagarakis-caldwell", "tondu-lopez", "force-based")

PathLike = Union[str, "os.PathLike[str]"]


def set_threads(n: Optional[int] = None) -> None:
    """Use ``n`` worker threads (1 to 1024) for every parallel call; ``None``: one per core.
    Results do not depend on it."""
    _native.set_threads(n)


def threads() -> int:
    """Worker threads of the module's pool."""
    return _native.threads()


def _broadcast(**arrays: Any) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast the arguments; return the common shape and each as a contiguous 1-D float64
    array (a view when no copy is needed)."""
    names = list(arrays)
    try:
        values = [np.asarray(arrays[k], dtype=np.float64) for k in names]
    except (TypeError, ValueError) as e:
        raise InputError(f"{', '.join(names)}: not numbers: {e}") from None
    try:
        b = np.broadcast_arrays(*values)
    except ValueError:
        shapes = ", ".join(f"{k} {v.shape}" for k, v in zip(names, values))
        raise InputError(
            f"cannot broadcast {shapes} together; give arrays of one shape, or shapes that "
            f"broadcast (e.g. pressures of shape (n, 1) and lengths of shape (m,))"
        ) from None
    shape = b[0].shape
    return shape, [np.ascontiguousarray(x).reshape(-1) for x in b]


def _shaped(a: np.ndarray, shape: tuple[int, ...]) -> Any:
    out = a.reshape(shape)
    return out.item() if shape == () else out


class Muscle:
    """A braided pneumatic muscle: braid, bladder and end fixtures (SI values).

    Build one with :meth:`prototype`, :meth:`from_toml`, :meth:`from_toml_str` or
    :meth:`family`; evaluate it with :meth:`force`, :meth:`stiffness` and :meth:`contraction`.
    """

    __slots__ = ("_m",)

    def __init__(self, native: "_native.Muscle"):
        if not isinstance(native, _native.Muscle):
            raise TypeError(
                "Muscle() is not built directly: use Muscle.prototype(code), "
                "Muscle.from_toml(path), Muscle.from_toml_str(text) or Muscle.family(...)"
            )
        self._m = native

    # --- construction -------------------------------------------------------------------
    @staticmethod
    def prototype(code: str) -> "Muscle":
        """A thesis prototype with the doumit-pet braid from its code: turns, braid diameter
        D_o (cm), end fixture (cm), bladder (cm, default 2.0), e.g. ``"n2_D1.9_E1.3_B2.0"``."""
        return Muscle(_native.Muscle.prototype(code))

    @staticmethod
    def from_toml(path: PathLike) -> "Muscle":
        """Read a muscle TOML file (as ``bpm design`` exports and ``bpm calibrate`` writes)."""
        return Muscle(_native.Muscle.from_toml(os.fspath(path)))

    @staticmethod
    def from_toml_str(text: str, file: str = "<string>") -> "Muscle":
        """Parse a muscle from TOML text; errors name ``file``."""
        return Muscle(_native.Muscle.from_toml_str(text, file))

    @staticmethod
    def family(
        family: Union[str, "os.PathLike[str]", "Muscle"] = "doumit-pet",
        *,
        turns: float,
        d_o_m: float,
        end_diameter_m: float,
    ) -> "Muscle":
        """The family member with ``turns`` revolutions, original braid diameter ``d_o_m``
        (m, at 20°) and end fixtures ``end_diameter_m`` (m), as ``bpm design`` builds its
        candidates. ``family``: ``"doumit-pet"``, a muscle TOML path, or a Muscle whose
        materials, walls, braid coverage and cone ratio carry over."""
        f = family._m if isinstance(family, Muscle) else os.fspath(family)
        return Muscle(
            _native.Muscle.family(f, turns=turns, d_o_m=d_o_m, end_diameter_m=end_diameter_m)
        )

    def to_toml(self, header: Optional[str] = None) -> str:
        """The muscle TOML text (SI values, unit in each key's name), ``header`` as comments."""
        return self._m.to_toml(header)

    def to_dict(self) -> dict:
        """The muscle as a nested dict (the keys of its TOML)."""
        return json.loads(self._m._to_json())

    # --- geometry -----------------------------------------------------------------------
    source = property(lambda self: self._m.source, doc="Where it came from (code, file, family).")
    turns = property(lambda self: self._m.turns, doc="Fibre turns n (dimensionless).")
    fibre_length_m = property(lambda self: self._m.fibre_length_m, doc="Fibre length L_y, m.")
    d_o_m = property(lambda self: self._m.d_o_m, doc="Original braid diameter D_o at 20°, m.")
    original_length_m = property(
        lambda self: self._m.original_length_m, doc="Original braid length L_o at 20°, m."
    )
    d90_m = property(lambda self: self._m.d90_m, doc="Braid diameter at 90°, D_90, m.")
    end_diameter_m = property(lambda self: self._m.end_diameter_m, doc="End fixture d, m.")
    cone_generator_m = property(
        lambda self: self._m.cone_generator_m, doc="Cone generator L_z of each end, m."
    )
    band_count = property(lambda self: self._m.band_count, doc="Fibre bands N (effective).")
    band_width_m = property(lambda self: self._m.band_width_m, doc="Band width w, m.")
    braid_thickness_m = property(
        lambda self: self._m.braid_thickness_m, doc="Braid wall thickness t_f, m."
    )
    fibre_modulus_pa = property(
        lambda self: self._m.fibre_modulus_pa, doc="Fibre Young's modulus E, Pa."
    )
    friction_static = property(
        lambda self: self._m.friction_static, doc="Static friction coefficient μ_s."
    )
    friction_dynamic = property(
        lambda self: self._m.friction_dynamic, doc="Dynamic friction coefficient μ_d."
    )
    bladder_diameter_m = property(
        lambda self: self._m.bladder_diameter_m, doc="Bladder outer diameter B, m."
    )
    bladder_thickness_m = property(
        lambda self: self._m.bladder_thickness_m, doc="Bladder wall thickness t_b, m."
    )
    bladder_length_m = property(
        lambda self: self._m.bladder_length_m, doc="Bladder original length, m."
    )
    jamming_angles_rad = property(
        lambda self: self._m.jamming_angles_rad, doc="Jamming angles (θ_js, θ_jc) (4-10), rad."
    )
    angle_range_rad = property(
        lambda self: self._m.angle_range_rad,
        doc="Middle braid angles (lowest, highest) the frustum model can take, rad.",
    )

    def length_range_m(self, model: str = "force-based") -> tuple[float, float]:
        """Overall lengths (shortest, longest), m, at which ``model`` can be evaluated."""
        return self._m.length_range_m(model)

    # --- models over arrays ---------------------------------------------------------------
    def force(
        self,
        pressure_pa: Any,
        length_m: Any,
        model: str = "force-based",
        motion: str = "contracting",
        errors: str = "raise",
        band: Any = None,
    ) -> Any:
        """Muscle force, N, at gauge pressure ``pressure_pa`` (Pa) and overall length
        ``length_m`` (m), broadcast over arrays.

        ``band``: a level (a fraction, ``0.9`` for 90 %) to return ``(force, lo, hi)`` instead,
        the prediction band of ``bpm predict --band``: the model's discrepancy law fitted to the
        built-in thesis tables at each length's L/L_y, ``lo = force·e^(−zσ)``, ``hi =
        force·e^(zσ)``.

        ``model``: one of :data:`MODELS`. ``motion``: ``"contracting"`` (friction lowers the
        force, the isometric/concentric case and ``bpm predict``), ``"stretching"`` or
        ``"frictionless"``. The force is not clipped: a slack muscle gives a negative value
        (``bpm predict`` reports ``max(F, 0)``). ``errors="raise"``: a point the model cannot
        evaluate (a length the braid cannot reach, a negative pressure) raises ModelError naming
        the first such point; ``errors="nan"``: NaN there.
        """
        shape, (p, l) = _broadcast(pressure_pa=pressure_pa, length_m=length_m)
        f = self._m._force(p, l, model, motion, errors)
        if band is None:
            return _shaped(f, shape)
        hw = self._m._band_half_width(l, float(band), model)
        lo, hi = f * np.exp(-hw), f * np.exp(hw)
        return tuple(_shaped(x, shape) for x in (f, lo, hi))

    def envelope(self, pressure_pa: Any, length_m: Any) -> Any:
        """Whether each state (gauge pressure ``pressure_pa`` in Pa, length ``length_m`` in m)
        lies inside the envelope the models were validated on (the ranges of the built-in
        thesis tables in L/L_y, pressure, braid angle, D_o and d/D_o): ``None`` inside, else a
        string naming each variable outside and how far, as ``bpm predict``'s ``envelope``
        column. A scalar for scalar inputs, else a list in broadcast (C) order."""
        shape, (p, l) = _broadcast(pressure_pa=pressure_pa, length_m=length_m)
        out = self._m._envelope(p, l)
        return out[0] if shape == () else out

    def stiffness(
        self,
        pressure_pa: Any,
        length_m: Any,
        n_g: float = 1.3,
        model: str = "full",
        motion: str = "contracting",
        errors: str = "raise",
    ) -> Any:
        """Stiffness dF/dL, N/m, of the sealed muscle (constant gas mass, P_abs V^n_g
        constant) at gauge pressure ``pressure_pa`` (Pa) and length ``length_m`` (m),
        broadcast over arrays. ``n_g``: polytropic index, 1 (isothermal) to 1.4 (adiabatic).
        ``model``: ``"full"`` (force-based model on the frustum geometry, thesis 5.7) or
        ``"cylindrical"`` (thesis 5-45, its gas term with the absolute pressure)."""
        shape, (p, l) = _broadcast(pressure_pa=pressure_pa, length_m=length_m)
        return _shaped(self._m._stiffness(p, l, float(n_g), model, motion, errors), shape)

    def contraction(
        self,
        pressure_pa: Any,
        mass_kg: Any,
        deflated_length_m: Any = None,
        model: str = "force-based",
        errors: str = "raise",
        full_output: bool = False,
    ) -> Any:
        """Static contraction, m, of the muscle lifting a hanging mass ``mass_kg`` (kg) when
        inflated to gauge pressure ``pressure_pa`` (Pa), from the deflated length
        ``deflated_length_m`` (m, with the mass hung; default: the frustum length at the braid
        angle as made, 20°), broadcast over arrays (the concentric tests of Tables A-1/A-2,
        ``bpm validate``). Zero where the muscle does not lift the mass.

        With ``full_output=True``: a dict of arrays ``contraction_m``, ``length_m`` (held
        length), ``lifts`` and ``at_limit`` (stopped at the shortest reachable length).
        """
        l0 = np.nan if deflated_length_m is None else deflated_length_m
        shape, (p, mass, l0) = _broadcast(
            pressure_pa=pressure_pa, mass_kg=mass_kg, deflated_length_m=l0
        )
        c, length, lifts, at_limit = self._m._contraction(p, mass, l0, model, errors)
        if full_output:
            return {
                "contraction_m": _shaped(c, shape),
                "length_m": _shaped(length, shape),
                "lifts": _shaped(lifts, shape),
                "at_limit": _shaped(at_limit, shape),
            }
        return _shaped(c, shape)

    def __repr__(self) -> str:
        return repr(self._m)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Muscle) and self._m == other._m

    __hash__ = None  # type: ignore[assignment]


# --- tables -------------------------------------------------------------------------------
def _table_text(data: Any, what: str) -> tuple[str, str]:
    """(name, CSV text) of a table given as a path, a CSV string, a pandas DataFrame or a
    mapping of column name -> sequence."""
    if isinstance(data, (str, os.PathLike)) and not (isinstance(data, str) and "\n" in data):
        path = os.fspath(data)
        try:
            with open(path, encoding="utf-8") as f:
                return path, f.read()
        except OSError as e:
            raise InputError(f"{path}: cannot read: {e.strerror or e}") from None
    if isinstance(data, str):
        return f"<{what} text>", data
    if hasattr(data, "to_csv") and hasattr(data, "columns"):
        return f"<{what} DataFrame>", data.to_csv(index=False)
    if isinstance(data, Mapping):
        cols = list(data)
        arrays = [np.asarray(data[c]).reshape(-1) for c in cols]
        n = {len(a) for a in arrays}
        if len(n) > 1:
            sizes = ", ".join(f"{c}: {len(a)}" for c, a in zip(cols, arrays))
            raise InputError(f"{what}: the columns have different lengths ({sizes})")
        buf = io.StringIO()
        buf.write(",".join(cols) + "\n")
        for i in range(n.pop() if n else 0):
            buf.write(",".join(_cell(a[i]) for a in arrays) + "\n")
        return f"<{what} dict>", buf.getvalue()
    raise InputError(
        f"{what}: must be a CSV path, CSV text, a pandas DataFrame or a dict of columns, "
        f"got {type(data).__name__}"
    )


def _cell(x: Any) -> str:
    if isinstance(x, (float, np.floating)):
        return "" if np.isnan(x) else repr(float(x))
    return str(x)


def _frame(columns: Mapping[str, np.ndarray], as_frame: Optional[bool]) -> Any:
    """A pandas DataFrame when pandas is installed (and ``as_frame`` is not False), else a
    NumPy structured array."""
    if as_frame is not False:
        try:
            import pandas as pd  # noqa: F401
        except ImportError:
            if as_frame:
                raise InputError("as_frame=True needs pandas; pip install pandas") from None
        else:
            return pd.DataFrame({k: np.asarray(v) for k, v in columns.items()})
    names = list(columns)
    n = len(next(iter(columns.values()))) if names else 0
    out = np.empty(n, dtype=[(k, np.asarray(columns[k]).dtype) for k in names])
    for k in names:
        out[k] = columns[k]
    return out


# --- design ---------------------------------------------------------------------------------
class Design:
    """The result of :func:`design`: what ``bpm design`` computes, in memory.

    Attributes: ``candidates`` (the ranked candidates of ``candidates.csv``), ``pareto`` (the
    Pareto front, ``pareto.csv``) and ``misses`` (the nearest infeasible candidates), each a
    pandas DataFrame if pandas is installed, else a NumPy structured array, with SI columns
    (``d_o_m``, ``turns``, ``pressure_pa`` gauge, ``rest_length_m``, ``stroke_m``,
    ``force_n``, ``air_m3`` free air, ``score``, ``miss_force_n``, ...; NaN where a quantity
    does not apply to the mode); ``summary`` (the dict of ``summary.json``); ``verdict``
    (the line ``bpm design`` prints); ``feasible``; ``best`` (the first candidate's
    :class:`Muscle`, or None); ``write(dir)``.
    """

    def __init__(self, native: Any, as_frame: Optional[bool] = None):
        self._d = native
        self._as_frame = as_frame
        self.name: str = native.name
        self.verdict: str = native.verdict
        self.feasible: bool = native.feasible
        self.summary: dict = json.loads(native._summary_json())

    def _list(self, which: str) -> Any:
        return _frame(self._d._columns(which), self._as_frame)

    @property
    def candidates(self) -> Any:
        """Ranked candidates (rank 1 first), SI columns."""
        return self._list("candidates")

    @property
    def pareto(self) -> Any:
        """The Pareto front over (pressure, rest length, air), SI columns."""
        return self._list("pareto")

    @property
    def misses(self) -> Any:
        """The nearest infeasible candidates, SI columns (``miss_*``: the shortfalls)."""
        return self._list("misses")

    @property
    def files(self) -> list[str]:
        """The files :meth:`write` writes, relative to its folder."""
        return list(self._d.files)

    def file(self, name: str) -> bytes:
        """One rendered file, e.g. ``"report.md"`` or ``"muscles/rank-1.toml"``."""
        return self._d.file(name)

    @property
    def report(self) -> str:
        """``report.md`` as text."""
        return self._d.file("report.md").decode("utf-8")

    def muscle(self, rank: int = 1) -> "Muscle":
        """The candidate muscle of ``rank`` (1-based), as ``muscles/rank-N.toml`` holds it."""
        name = f"muscles/rank-{rank}.toml"
        if name not in self._d.files:
            raise InputError(
                f"rank {rank}: no such candidate; the run kept {len(self.candidates)} "
                f"(ranks 1 to {len(self.candidates)})"
            )
        return Muscle.from_toml_str(self._d.file(name).decode("utf-8"), name)

    @property
    def best(self) -> Optional["Muscle"]:
        """The best feasible candidate's muscle, or None."""
        return self.muscle(1) if self.feasible else None

    def write(self, dir: PathLike, force: bool = False) -> None:
        """Write the result folder as ``bpm design --out DIR`` does (whole or nothing, its
        ``.bpm-result.json`` marker, the same files). Another command's result or a foreign
        non-empty folder is refused with OutputError unless ``force=True``."""
        self._d.write(os.fspath(dir), force)

    def __repr__(self) -> str:
        return f"Design({self.name!r}: {self.verdict})"


def _spec_text(spec: Any) -> tuple[str, Optional[str], str]:
    """(TOML text, path or None, file label) of a spec given as a path, TOML text or dict."""
    if isinstance(spec, Mapping):
        return _dict_to_toml(spec), None, "<dict>"
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and "\n" not in spec
                                         and "=" not in spec):
        path = os.fspath(spec)
        try:
            with open(path, encoding="utf-8") as f:
                return f.read(), path, path
        except OSError as e:
            raise InputError(f"{path}: cannot read the spec: {e.strerror or e}") from None
    if isinstance(spec, str):
        return spec, None, "<string>"
    raise InputError(
        f"spec: must be a path, TOML text or a dict, got {type(spec).__name__}; "
        f"e.g. design('specs/thesis-concentric.toml')"
    )


def _toml_value(v: Any, key: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x, key) for x in v) + "]"
    raise InputError(f"spec key {key}: cannot write a {type(v).__name__} as TOML")


def _dict_to_toml(d: Mapping[str, Any]) -> str:
    """TOML text of a spec dict (tables as nested dicts), in key order."""
    out: list[str] = []

    def table(prefix: str, t: Mapping[str, Any]) -> None:
        plain = [(k, v) for k, v in t.items() if not isinstance(v, Mapping)]
        nested = [(k, v) for k, v in t.items() if isinstance(v, Mapping)]
        if prefix and (plain or not nested):
            out.append(f"[{prefix}]")
        for k, v in plain:
            if v is None:
                continue
            out.append(f"{_key(k)} = {_toml_value(v, prefix + '.' + k if prefix else k)}")
        for k, v in nested:
            table(f"{prefix}.{_key(k)}" if prefix else _key(k), v)

    table("", d)
    return "\n".join(out) + "\n"


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def design(
    spec: Union[PathLike, str, Mapping[str, Any]],
    muscle: Optional[PathLike] = None,
    as_frame: Optional[bool] = None,
) -> Design:
    """Run the design sweep of ``bpm design`` on a requirement spec.

    ``spec``: a spec file path, TOML text, or a dict of the same tables (``{"name": ...,
    "requirements": {"force": "225 N", ...}, ...}``; values with units are strings as in the
    TOML). ``muscle``: a muscle TOML to build the candidates from instead of the spec's
    ``design.muscle`` (``bpm design --muscle``). ``as_frame``: candidate lists as pandas
    DataFrames (default when pandas is installed) or NumPy structured arrays (False).

    A spec that does not validate raises SpecError with the CLI's message and its ``file``,
    ``line`` and ``column``; a sweep estimated beyond 30 min is refused up front (InputError).
    No feasible design is not an error: ``result.feasible`` is False and ``result.verdict``
    says why.
    """
    text, path, label = _spec_text(spec)
    cwd = os.getcwd()
    if path is None:
        ident = f"python {label}"
        native = _native._design(text, label, cwd, ident, None,
                                 None if muscle is None else os.fspath(muscle))
    else:
        native = _native._design(text, path, cwd, path, path,
                                 None if muscle is None else os.fspath(muscle))
    return Design(native, as_frame)


# --- validate, simulate, calibrate -----------------------------------------------------------
def validate(
    isometric: Any = None,
    concentric: Any = None,
    models: Optional[Iterable[str]] = None,
    muscle: Optional["Muscle"] = None,
    floor: bool = False,
) -> dict:
    """Put the static models next to measured data, as ``bpm validate --format json``.

    ``isometric`` (columns n, d_o_cm, end_cm, pressure_kpa, length_cm[, max_force_n]
    [, bladder_cm]) and ``concentric`` (n, d_o_cm, end_cm, supply_kpa, mass_kg, bladder_cm,
    deflated_length_cm[, contraction_cm]): CSV paths, CSV text, DataFrames or dicts of
    columns; both None: the thesis tables A-1/A-2 and A-5/A-6. ``models``: ids of
    :data:`MODELS` (default all). ``muscle``: a Muscle whose materials replace the doumit-pet
    preset's for every row (e.g. a calibrated one). ``floor``: also the error the rows leave
    to any model of the state and what they ask of an end effect (``bpm validate --floor``,
    key ``floor``, its ``ends`` the end offsets). Returns the JSON report as a dict.
    """
    iso = None if isometric is None else _table_text(isometric, "isometric")
    con = None if concentric is None else _table_text(concentric, "concentric")
    ids = None if models is None else [models] if isinstance(models, str) else list(models)
    native = None if muscle is None else muscle._m
    return json.loads(_native._validate(iso, con, ids, native, floor))


class Simulation(dict):
    """The time series of :func:`simulate` (a dict of NumPy arrays: ``t_s``, ``pressure_pa``
    gauge, ``length_m``, ``contraction_m``, ``velocity_m_s``, ``force_n``, ``inflow_kg_s``,
    ``outflow_kg_s``, ``phase``) with ``summary``, the dict of ``bpm simulate``'s
    ``summary.json``."""

    summary: dict

    def frame(self) -> Any:
        """The time series as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(dict(self))


def simulate(
    muscle: "Muscle",
    supply_pa: float,
    mass_kg: float,
    inlet_area_m2: float,
    exhaust_area_m2: Optional[float] = None,
    area_basis: str = "absolute",
    schedule: Optional[str] = None,
    duration_s: float = 10.0,
    n_g: float = 1.3,
    deflated_length_m: Optional[float] = None,
    friction_sharpness_s_per_m: Optional[float] = None,
    sample_interval_s: Optional[float] = None,
) -> Simulation:
    """Simulate the muscle lifting a hanging mass on its valves, as ``bpm simulate``.

    ``supply_pa``: supply gauge pressure, Pa. ``mass_kg``: hanging mass, kg.
    ``inlet_area_m2`` / ``exhaust_area_m2`` (default the inlet's): valve effective areas fully
    open, m²; ``area_basis="gauge"`` for areas identified with the gauge pressure in the
    choked-flow law (as the thesis's 0.00258 cm²). ``schedule``: e.g.
    ``"inflate:5s,hold:2s,exhaust:3s"`` (default: inflate for ``duration_s`` s). ``n_g``:
    polytropic index 1 to 1.4. ``deflated_length_m``: with the mass hung (default: the frustum
    length at 20°). ``friction_sharpness_s_per_m``: the thesis's smoothed friction
    μ_d tanh(K_f v) with this K_f (s/m) instead of Coulomb friction.
    """
    cols, summary = _native._simulate(
        muscle._m, float(supply_pa), float(mass_kg), float(inlet_area_m2),
        None if exhaust_area_m2 is None else float(exhaust_area_m2), area_basis, schedule,
        float(duration_s), float(n_g),
        None if deflated_length_m is None else float(deflated_length_m),
        None if friction_sharpness_s_per_m is None else float(friction_sharpness_s_per_m),
        None if sample_interval_s is None else float(sample_interval_s),
    )
    out = Simulation(cols)
    out.summary = json.loads(summary)
    return out


class Calibration:
    """The result of :func:`calibrate`: ``muscle`` (the fitted Muscle; of the first prototype
    when the data hold several), ``prototypes`` (key -> fitted Muscle), ``params`` (name ->
    dict of ``value``, ``std_error``, ``start``, ``lower``, ``upper``, SI), ``rms_n``,
    ``start_rms_n``, ``residuals`` (dict of arrays) and ``report`` (everything, the dict of
    ``bpm calibrate --format json``)."""

    def __init__(self, report: dict, muscle: "Muscle", prototypes: dict):
        self.report = report
        self.muscle = muscle
        self.prototypes = prototypes
        self.params = {
            v["param"]: {k: v[k] for k in ("value", "std_error", "start", "lower", "upper")}
            for v in report["values"]
        }
        self.rms_n: float = report["rms_n"]
        self.start_rms_n: float = report["start_rms_n"]
        self.warnings: list = report["warnings"]
        res = report["residuals"]
        self.residuals = {
            k: np.array([r[k] for r in res])
            for k in ("row", "length_m", "pressure_pa", "measured_n", "start_n", "predicted_n")
        }

    def std_error(self, name: str) -> Optional[float]:
        """Standard error of a fitted parameter (SI; None where the data do not fix it)."""
        return self.params[name]["std_error"]

    def __repr__(self) -> str:
        fitted = ", ".join(
            f"{k} = {v['value']:.6g} ± {v['std_error']:.2g}" if v["std_error"] is not None
            else f"{k} = {v['value']:.6g}"
            for k, v in self.params.items()
        )
        return f"Calibration({fitted}; RMS {self.rms_n:.3f} N, from {self.start_rms_n:.3f} N)"


def calibrate(
    data: Any,
    fit: Optional[Sequence[str]] = None,
    muscle: Optional["Muscle"] = None,
    family: str = "braid",
) -> Calibration:
    """Fit physical parameters of the force-based model to measured isometric forces, as
    ``bpm calibrate``.

    ``data``: a CSV path, CSV text, DataFrame or dict of columns: length_cm or length_m,
    pressure_kpa (gauge), force_n, and either prototype columns (n, d_o_cm, end_cm[,
    bladder_cm], or nominal_length_m, inner_diameter_mm for a commercial muscle) or a starting
    ``muscle``. ``fit``: parameter names (friction, cone, bladder_thickness,
    bladder_stiffness, bladder_diameter, wall, fibre_length, turns, wall_c10, wall_c01,
    wall_rest_length); default as the CLI. ``family``: how commercial rows are built, ``"braid"``
    (a braid over a thin bladder) or ``"tube"`` (fibres embedded in a thick rubber wall, e.g.
    Festo DMSP), as ``bpm calibrate --family``.
    """
    name, text = _table_text(data, "calibration data")
    fit_list = None if fit is None else [fit] if isinstance(fit, str) else list(fit)
    js, fitted, protos = _native._calibrate(name, text, fit_list,
                                            None if muscle is None else muscle._m, family)
    return Calibration(json.loads(js), Muscle(fitted), {k: Muscle(m) for k, m in protos})
