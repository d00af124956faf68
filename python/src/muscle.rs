//! `bpm_design.Muscle`: one muscle description and its static models over arrays of points.
//!
//! The array kernels take 1-D float64 arrays of equal length (the Python layer broadcasts and
//! reshapes) and evaluate every point with the library's functions, in parallel on the module's
//! pool without the GIL. A point the model cannot evaluate is an error naming the first such
//! point (lowest index, whatever the thread count), or NaN with `errors="nan"`.

use crate::{Error, PyRes, run_detached};
use bpm_design::model::equilibrium::hanging_equilibrium;
use bpm_design::model::family::MuscleFamily;
use bpm_design::model::force::ForceBased;
use bpm_design::model::{GaugePressure, ModelError, ModelId, Motion, Muscle, geometry, stiffness};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use rayon::prelude::*;

/// Points per parallel task.
const CHUNK: usize = 4096;

/// A braided pneumatic muscle (SI inside: m, Pa gauge, N).
///
/// Build one with `Muscle.prototype("n2_D1.9_E1.3_B2.0")`, `Muscle.from_toml(path)`,
/// `Muscle.from_toml_str(text)` or `Muscle.family("doumit-pet", turns=, d_o_m=,
/// end_diameter_m=)`.
#[pyclass(name = "Muscle", module = "bpm_design._native", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct PyMuscle {
    pub(crate) inner: Muscle,
    /// Where it came from (a prototype code, a file, a family), for `repr`.
    pub(crate) source: String,
}

fn parse_motion(s: &str) -> Result<Motion, Error> {
    match s {
        "contracting" => Ok(Motion::Contracting),
        "stretching" => Ok(Motion::Stretching),
        "frictionless" => Ok(Motion::Frictionless),
        other => Err(Error::Input(format!(
            "motion: \"{other}\" is not one of contracting, stretching, frictionless; e.g. motion=\"contracting\""
        ))),
    }
}

pub(crate) fn parse_model(s: &str) -> Result<ModelId, Error> {
    ModelId::parse(s).map_err(|e| Error::Input(format!("model: {e}")))
}

fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> Result<&'a [f64], Error> {
    a.as_slice()
        .map_err(|e| Error::Internal(format!("{name}: not a contiguous float64 array: {e}")))
}

/// Evaluate `f(i)` for i in 0..n in parallel chunks. With `nan_errors`, a failing point is NaN;
/// otherwise the error of the lowest failing index is returned, described by `describe`.
fn par_eval(
    n: usize,
    nan_errors: bool,
    f: impl Fn(usize) -> Result<f64, ModelError> + Sync,
    describe: impl Fn(usize, ModelError) -> Error,
) -> Result<Vec<f64>, Error> {
    let mut out = vec![0.0; n];
    let first_err = out
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut err = None;
            for (k, slot) in chunk.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                match f(i) {
                    Ok(v) => *slot = v,
                    Err(e) => {
                        *slot = f64::NAN;
                        if err.is_none() && !nan_errors {
                            err = Some((i, e));
                        }
                    }
                }
            }
            err
        })
        .reduce(
            || None,
            |a, b| match (a, b) {
                (Some(x), Some(y)) => Some(if x.0 <= y.0 { x } else { y }),
                (x, None) => x,
                (None, y) => y,
            },
        );
    match first_err {
        Some((i, e)) => Err(describe(i, e)),
        None => Ok(out),
    }
}

fn point_error(i: usize, p: f64, x: (&str, f64), e: ModelError) -> Error {
    let what = format!(
        "point {i} (pressure_pa = {p}, {} = {}): {e}; pass errors=\"nan\" to get NaN there instead",
        x.0, x.1
    );
    match e {
        ModelError::Numerical(_) => Error::Internal(what),
        _ => Error::Model(what),
    }
}

fn nan_flag(errors: &str) -> Result<bool, Error> {
    match errors {
        "raise" => Ok(false),
        "nan" => Ok(true),
        other => Err(Error::Input(format!(
            "errors: \"{other}\" is not \"raise\" or \"nan\"; e.g. errors=\"nan\""
        ))),
    }
}

fn same_len(a: usize, b: usize, names: (&str, &str)) -> Result<(), Error> {
    if a == b {
        Ok(())
    } else {
        Err(Error::Internal(format!(
            "{} and {} have {a} and {b} points after broadcasting",
            names.0, names.1
        )))
    }
}

impl PyMuscle {
    fn new(inner: Muscle, source: String) -> PyMuscle {
        PyMuscle { inner, source }
    }
}

#[pymethods]
impl PyMuscle {
    /// Muscle.prototype(code: str) -> Muscle
    ///
    /// A thesis prototype with the doumit-pet braid, from its code: turns, braid diameter D_o
    /// (cm), end fixture (cm), bladder (cm, default 2.0), e.g. "n2_D1.9_E1.3_B2.0" (supply,
    /// mass and length parts such as P207 or M4.6 are accepted and ignored).
    #[staticmethod]
    fn prototype(py: Python<'_>, code: &str) -> PyRes<PyMuscle> {
        let built = crate::guard(|| {
            let (n, d_o, end, b) =
                bpm_design::simulate::parse_prototype(code).map_err(Error::Input)?;
            Muscle::doumit_pet(n, d_o, end, b)
                .map_err(|e| Error::Model(format!("prototype \"{code}\": {e}")))
        });
        built
            .map(|m| PyMuscle::new(m, code.to_string()))
            .map_err(|e| e.into_py(py))
    }

    /// Muscle.from_toml(path) -> Muscle
    ///
    /// Read a muscle TOML file (as `bpm design` exports for a candidate and `bpm calibrate`
    /// writes). Raises SpecError (file, line, column) for bad TOML, ModelError for values out of
    /// range, InputError for an unreadable file.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyRes<PyMuscle> {
        crate::guard(|| Ok(bpm_design::muscle_file::load(&path)?))
            .map(|m| PyMuscle::new(m, path.display().to_string()))
            .map_err(|e| e.into_py(py))
    }

    /// Muscle.from_toml_str(text, file="<string>") -> Muscle
    ///
    /// Parse a muscle from TOML text (errors name `file`).
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_toml_str(py: Python<'_>, text: &str, file: &str) -> PyRes<PyMuscle> {
        crate::guard(|| Ok(bpm_design::muscle_file::parse(file, text)?))
            .map(|m| PyMuscle::new(m, file.to_string()))
            .map_err(|e| e.into_py(py))
    }

    /// Muscle.family(family="doumit-pet", *, turns, d_o_m, end_diameter_m) -> Muscle
    ///
    /// The member of a muscle family with `turns` revolutions, original braid diameter `d_o_m`
    /// (m, at 20°) and end fixtures `end_diameter_m` (m): the candidate muscle `bpm design`
    /// builds. `family` is "doumit-pet" (the thesis PET braid with B = D_o), a muscle TOML path,
    /// or a Muscle whose materials, walls, coverage and cone ratio carry over.
    #[staticmethod]
    #[pyo3(signature = (family = None, *, turns, d_o_m, end_diameter_m))]
    fn family(
        py: Python<'_>,
        family: Option<&Bound<'_, PyAny>>,
        turns: f64,
        d_o_m: f64,
        end_diameter_m: f64,
    ) -> PyRes<PyMuscle> {
        let fam = match family {
            None => MuscleFamily::doumit_pet(),
            Some(obj) => {
                if let Ok(m) = obj.extract::<PyMuscle>() {
                    MuscleFamily::from_muscle(m.source.clone(), m.inner.clone())
                } else if let Ok(s) = obj.extract::<std::path::PathBuf>() {
                    if s.as_os_str() == "doumit-pet" {
                        MuscleFamily::doumit_pet()
                    } else {
                        let m = crate::guard(|| Ok(bpm_design::muscle_file::load(&s)?))
                            .map_err(|e| e.into_py(py))?;
                        MuscleFamily::from_muscle(s.display().to_string(), m)
                    }
                } else {
                    return Err(Error::Input(
                        "family: must be \"doumit-pet\", a muscle TOML path or a Muscle; e.g. family=\"doumit-pet\"".into(),
                    )
                    .into_py(py));
                }
            }
        };
        let source = format!(
            "{} n = {turns}, D_o = {} m, d = {} m",
            fam.source, d_o_m, end_diameter_m
        );
        crate::guard(|| Ok(fam.build(turns, d_o_m, end_diameter_m)?))
            .map(|m| PyMuscle::new(m, source))
            .map_err(|e| e.into_py(py))
    }

    /// to_toml(header=None) -> str
    ///
    /// The muscle TOML text (SI values; the unit is in each key's name), with `header` as
    /// comment lines.
    #[pyo3(signature = (header = None))]
    fn to_toml(&self, py: Python<'_>, header: Option<&str>) -> PyRes<String> {
        let default = format!(
            "bpm-design muscle ({})\nSI values; the unit is in each key's name.",
            self.source
        );
        crate::guard(|| {
            Ok(bpm_design::muscle_file::to_toml(
                &self.inner,
                header.unwrap_or(&default),
            ))
        })
        .map_err(|e| e.into_py(py))
    }

    /// The muscle as JSON text (the serde form of the TOML), for `to_dict()`.
    fn _to_json(&self, py: Python<'_>) -> PyRes<String> {
        serde_json::to_string(&self.inner)
            .map_err(|e| Error::Internal(format!("cannot serialise the muscle: {e}")).into_py(py))
    }

    /// Where the muscle came from (prototype code, file or family member).
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }
    /// Fibre turns n over the braid (dimensionless, may be fractional).
    #[getter]
    fn turns(&self) -> f64 {
        self.inner.braid.turns
    }
    /// Uncoiled fibre length L_y, m.
    #[getter]
    fn fibre_length_m(&self) -> f64 {
        self.inner.braid.fibre_length_m
    }
    /// Original braid diameter D_o at θ_o = 20°, m.
    #[getter]
    fn d_o_m(&self) -> f64 {
        self.inner.braid.original_diameter_m()
    }
    /// Original braid length L_o = L_y cos 20°, m.
    #[getter]
    fn original_length_m(&self) -> f64 {
        self.inner.braid.original_length_m()
    }
    /// Braid diameter at 90°, D_90 = L_y / (π n), m.
    #[getter]
    fn d90_m(&self) -> f64 {
        self.inner.braid.d90_m()
    }
    /// End-fixture diameter d, m.
    #[getter]
    fn end_diameter_m(&self) -> f64 {
        self.inner.end_diameter_m
    }
    /// Cone generator length L_z of each end, m.
    #[getter]
    fn cone_generator_m(&self) -> f64 {
        self.inner.cone_generator_m
    }
    /// Number of fibre bands N (effective).
    #[getter]
    fn band_count(&self) -> f64 {
        self.inner.braid.band_count
    }
    /// Width w of one band, m.
    #[getter]
    fn band_width_m(&self) -> f64 {
        self.inner.braid.band_width_m
    }
    /// Braid wall thickness t_f, m.
    #[getter]
    fn braid_thickness_m(&self) -> f64 {
        self.inner.braid.thickness_m
    }
    /// Fibre Young's modulus E, Pa.
    #[getter]
    fn fibre_modulus_pa(&self) -> f64 {
        self.inner.braid.fibre_modulus_pa
    }
    /// Static fibre-on-fibre friction coefficient μ_s (dimensionless).
    #[getter]
    fn friction_static(&self) -> f64 {
        self.inner.braid.friction_static
    }
    /// Dynamic fibre-on-fibre friction coefficient μ_d (dimensionless).
    #[getter]
    fn friction_dynamic(&self) -> f64 {
        self.inner.braid.friction_dynamic
    }
    /// Bladder original outer diameter B, m.
    #[getter]
    fn bladder_diameter_m(&self) -> f64 {
        self.inner.bladder.diameter_m
    }
    /// Bladder wall thickness t_b, m.
    #[getter]
    fn bladder_thickness_m(&self) -> f64 {
        self.inner.bladder.thickness_m
    }
    /// Bladder original length, m.
    #[getter]
    fn bladder_length_m(&self) -> f64 {
        self.inner.bladder.length_m
    }
    /// Jamming angles (θ_js, θ_jc) of the braid (4-10), rad.
    #[getter]
    fn jamming_angles_rad(&self, py: Python<'_>) -> PyRes<(f64, f64)> {
        crate::guard(|| Ok(geometry::jamming_angles(&self.inner.braid)?)).map_err(|e| e.into_py(py))
    }
    /// Middle braid angles (lowest, highest) the frustum model can take, rad.
    #[getter]
    fn angle_range_rad(&self, py: Python<'_>) -> PyRes<(f64, f64)> {
        crate::guard(|| Ok(geometry::frustum_angle_range(&self.inner)?)).map_err(|e| e.into_py(py))
    }

    /// length_range_m(model="force-based") -> (float, float)
    ///
    /// Overall lengths (shortest, longest) in m at which `model` can be evaluated.
    #[pyo3(signature = (model = "force-based"))]
    fn length_range_m(&self, py: Python<'_>, model: &str) -> PyRes<(f64, f64)> {
        crate::guard(|| Ok(parse_model(model)?.model().length_range(&self.inner)?))
            .map_err(|e| e.into_py(py))
    }

    /// Force kernel: 1-D gauge pressures (Pa) and lengths (m) of equal size -> forces (N).
    fn _force<'py>(
        &self,
        py: Python<'py>,
        pressure_pa: PyReadonlyArray1<'py, f64>,
        length_m: PyReadonlyArray1<'py, f64>,
        model: &str,
        motion: &str,
        errors: &str,
    ) -> PyRes<Bound<'py, PyArray1<f64>>> {
        let (p, l) = (
            slice("pressure_pa", &pressure_pa).map_err(|e| e.into_py(py))?,
            slice("length_m", &length_m).map_err(|e| e.into_py(py))?,
        );
        let m = &self.inner;
        let out = run_detached(py, || {
            same_len(p.len(), l.len(), ("pressure_pa", "length_m"))?;
            let (id, motion, nan) = (
                parse_model(model)?,
                parse_motion(motion)?,
                nan_flag(errors)?,
            );
            let describe = |i: usize, e| point_error(i, p[i], ("length_m", l[i]), e);
            if id == ModelId::ForceBased {
                // One reachable-angle range for every point (force_at_length finds it per call).
                let range = geometry::frustum_angle_range(m)?;
                par_eval(
                    p.len(),
                    nan,
                    |i| {
                        ForceBased::force_at_length_within(
                            m,
                            l[i],
                            GaugePressure(p[i]),
                            motion,
                            range,
                        )
                    },
                    describe,
                )
            } else {
                let model = id.model();
                par_eval(
                    p.len(),
                    nan,
                    |i| model.force_at_length(m, l[i], GaugePressure(p[i]), motion),
                    describe,
                )
            }
        })?;
        Ok(out.into_pyarray(py))
    }

    /// Envelope kernel: gauge pressures (Pa) and lengths (m) of equal size -> for each point
    /// `None` inside the validity envelope of the built-in tables, or what lies outside.
    fn _envelope(
        &self,
        py: Python<'_>,
        pressure_pa: PyReadonlyArray1<'_, f64>,
        length_m: PyReadonlyArray1<'_, f64>,
    ) -> PyRes<Vec<Option<String>>> {
        let (p, l) = (
            slice("pressure_pa", &pressure_pa).map_err(|e| e.into_py(py))?,
            slice("length_m", &length_m).map_err(|e| e.into_py(py))?,
        );
        crate::guard(|| {
            same_len(p.len(), l.len(), ("pressure_pa", "length_m"))?;
            let env = bpm_design::validate::envelope::builtin()
                .map_err(crate::errors::Error::Internal)?;
            Ok(p.iter()
                .zip(l)
                .map(|(&p, &l)| {
                    env.check(bpm_design::model::envelope::State {
                        muscle: &self.inner,
                        length_m: l,
                        pressure_pa: p,
                    })
                })
                .collect())
        })
        .map_err(|e| e.into_py(py))
    }

    /// Band kernel: lengths (m) -> the half-width z σ(c) in ln F of `model`'s prediction band at
    /// `level` (a fraction), its discrepancy law on the built-in isometric tables at each
    /// length's state c = L / L_y (`bpm predict --band`).
    fn _band_half_width<'py>(
        &self,
        py: Python<'py>,
        length_m: PyReadonlyArray1<'py, f64>,
        level: f64,
        model: &str,
    ) -> PyRes<Bound<'py, PyArray1<f64>>> {
        let l = slice("length_m", &length_m).map_err(|e| e.into_py(py))?;
        let ly = self.inner.braid.fibre_length_m;
        let out = crate::guard(|| {
            let level = bpm_design::model::band::check_level(level)?;
            let law = bpm_design::validate::band::builtin_force_law(parse_model(model)?)?;
            Ok(l.iter()
                .map(|&x| law.half_width(x / ly, level, 0.0))
                .collect::<Vec<f64>>())
        })
        .map_err(|e| e.into_py(py))?;
        Ok(out.into_pyarray(py))
    }

    /// Stiffness kernel: gauge pressures (Pa) and lengths (m) -> dF/dL at constant gas mass
    /// (N/m) with the full ("full") or cylindrical (5-45, "cylindrical") model.
    #[allow(clippy::too_many_arguments)]
    fn _stiffness<'py>(
        &self,
        py: Python<'py>,
        pressure_pa: PyReadonlyArray1<'py, f64>,
        length_m: PyReadonlyArray1<'py, f64>,
        n_g: f64,
        model: &str,
        motion: &str,
        errors: &str,
    ) -> PyRes<Bound<'py, PyArray1<f64>>> {
        let (p, l) = (
            slice("pressure_pa", &pressure_pa).map_err(|e| e.into_py(py))?,
            slice("length_m", &length_m).map_err(|e| e.into_py(py))?,
        );
        let m = &self.inner;
        let out = run_detached(py, || {
            same_len(p.len(), l.len(), ("pressure_pa", "length_m"))?;
            let (motion, nan) = (parse_motion(motion)?, nan_flag(errors)?);
            let describe = |i: usize, e| point_error(i, p[i], ("length_m", l[i]), e);
            match model {
                "full" => {
                    let range = geometry::frustum_angle_range(m)?;
                    par_eval(
                        p.len(),
                        nan,
                        |i| {
                            let t = geometry::frustum_angle_at_length_within(m, l[i], range)?;
                            stiffness::stiffness_full_within(
                                m,
                                t,
                                GaugePressure(p[i]),
                                n_g,
                                motion,
                                range,
                            )
                        },
                        describe,
                    )
                }
                "cylindrical" => par_eval(
                    p.len(),
                    nan,
                    |i| {
                        let t = geometry::cylindrical_angle(&m.braid, l[i])?;
                        stiffness::stiffness_cylindrical(m, t, GaugePressure(p[i]), n_g)
                    },
                    describe,
                ),
                other => Err(Error::Input(format!(
                    "model: \"{other}\" is not \"full\" (force-based model, frustum geometry) or \"cylindrical\" (thesis 5-45); e.g. model=\"full\""
                ))),
            }
        })?;
        Ok(out.into_pyarray(py))
    }

    /// Hanging-mass kernel: gauge pressures (Pa), masses (kg) and deflated lengths (m; NaN:
    /// the frustum length at 20°) -> (contraction m, length m, lifts, at_limit).
    #[allow(clippy::type_complexity)]
    fn _contraction<'py>(
        &self,
        py: Python<'py>,
        pressure_pa: PyReadonlyArray1<'py, f64>,
        mass_kg: PyReadonlyArray1<'py, f64>,
        deflated_length_m: PyReadonlyArray1<'py, f64>,
        model: &str,
        errors: &str,
    ) -> PyRes<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let (p, mass, l0) = (
            slice("pressure_pa", &pressure_pa).map_err(|e| e.into_py(py))?,
            slice("mass_kg", &mass_kg).map_err(|e| e.into_py(py))?,
            slice("deflated_length_m", &deflated_length_m).map_err(|e| e.into_py(py))?,
        );
        let m = &self.inner;
        let (c, len, lifts, limit) = run_detached(py, || {
            same_len(p.len(), mass.len(), ("pressure_pa", "mass_kg"))?;
            same_len(p.len(), l0.len(), ("pressure_pa", "deflated_length_m"))?;
            let (id, nan) = (parse_model(model)?, nan_flag(errors)?);
            let model = id.model();
            let default_l0 = if l0.iter().any(|x| x.is_nan()) {
                Some(
                    bpm_design::simulate::default_deflated_length(m)
                        .map_err(|e| Error::Model(format!("deflated_length_m (default): {e}"))),
                )
            } else {
                None
            };
            let eqs: Vec<Result<_, (usize, ModelError)>> = (0..p.len())
                .into_par_iter()
                .with_min_len(64)
                .map(|i| {
                    let l0i = if l0[i].is_nan() {
                        match &default_l0 {
                            Some(Ok(v)) => *v,
                            _ => return Ok(None),
                        }
                    } else {
                        l0[i]
                    };
                    hanging_equilibrium(model, m, GaugePressure(p[i]), mass[i], l0i)
                        .map(Some)
                        .map_err(|e| (i, e))
                })
                .collect();
            if let Some(Err(_)) = &default_l0 {
                return Err(default_l0.and_then(Result::err).expect("an error"));
            }
            let n = p.len();
            let (mut c, mut len) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            let (mut lifts, mut limit) = (vec![false; n], vec![false; n]);
            for (i, r) in eqs.into_iter().enumerate() {
                match r {
                    Ok(Some(e)) => {
                        c[i] = e.contraction_m;
                        len[i] = e.length_m;
                        lifts[i] = e.lifts;
                        limit[i] = e.at_limit;
                    }
                    Ok(None) => {}
                    Err((i, e)) if !nan => {
                        return Err(point_error(i, p[i], ("mass_kg", mass[i]), e));
                    }
                    Err(_) => {}
                }
            }
            Ok((c, len, lifts, limit))
        })?;
        Ok((
            c.into_pyarray(py),
            len.into_pyarray(py),
            lifts.into_pyarray(py),
            limit.into_pyarray(py),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Muscle({:?}: n = {}, D_o = {:.4} cm, d = {:.4} cm, B = {:.4} cm, L_o = {:.3} cm)",
            self.source,
            self.inner.braid.turns,
            self.inner.braid.original_diameter_m() * 100.0,
            self.inner.end_diameter_m * 100.0,
            self.inner.bladder.diameter_m * 100.0,
            self.inner.braid.original_length_m() * 100.0
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyMuscle>()
            .is_ok_and(|o| o.inner == self.inner)
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMuscle>()
}
