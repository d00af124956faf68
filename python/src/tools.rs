//! `validate`, `simulate` and `calibrate`: the library's runs of `bpm validate`, `bpm simulate`
//! and `bpm calibrate`, with tables in as CSV text and results out as JSON text (for dicts) and
//! NumPy arrays. The Python layer turns DataFrames and dicts of arrays into the CSV text.

use crate::muscle::{PyMuscle, parse_model};
use crate::{Error, PyRes, run_detached};
use bpm_design::calibrate::{self as cal, CalibrationData, CalibrationRequest, Param};
use bpm_design::model::ModelId;
use bpm_design::model::dynamics::{Phase, PhaseKind};
use bpm_design::simulate::{self as sim, AreaBasis};
use bpm_design::spec::MuscleFamily;
use bpm_design::validate::{CONCENTRIC_COLUMNS, ISOMETRIC_COLUMNS};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn data_error(e: bpm_design::data::DataError) -> Error {
    Error::Input(e.to_string())
}

/// _validate(isometric, concentric, models, muscle, floor) -> str (the JSON of `bpm validate
/// --format json`, with `--floor` when `floor`). Tables are (name, CSV text); both None: the
/// thesis tables.
#[pyfunction]
#[pyo3(signature = (isometric = None, concentric = None, models = None, muscle = None, floor = false))]
fn _validate(
    py: Python<'_>,
    isometric: Option<(String, String)>,
    concentric: Option<(String, String)>,
    models: Option<Vec<String>>,
    muscle: Option<PyMuscle>,
    floor: bool,
) -> PyRes<String> {
    run_detached(py, move || {
        let mut ids: Vec<ModelId> = Vec::new();
        for m in models.unwrap_or_default() {
            let id = parse_model(&m)?;
            if !ids.contains(&id) {
                ids.push(id);
            }
        }
        if ids.is_empty() {
            ids = ModelId::ALL.to_vec();
        }
        let (iso, con) = match (&isometric, &concentric) {
            (None, None) => {
                let (i, c) = bpm_design::validate::builtin_tables()
                    .map_err(|e| Error::Internal(e.to_string()))?;
                (Some(i), Some(c))
            }
            (i, c) => (
                i.as_ref()
                    .map(|(n, t)| bpm_design::data::parse_table(n, t, &ISOMETRIC_COLUMNS))
                    .transpose()
                    .map_err(data_error)?,
                c.as_ref()
                    .map(|(n, t)| bpm_design::data::parse_table(n, t, &CONCENTRIC_COLUMNS))
                    .transpose()
                    .map_err(data_error)?,
            ),
        };
        let family = muscle.map(|m| MuscleFamily::from_muscle(m.source.clone(), m.inner.clone()));
        let mut v =
            bpm_design::validate::validate(iso.as_ref(), con.as_ref(), &ids, family.as_ref());
        if floor {
            v.add_floor(iso.as_ref(), con.as_ref());
        }
        // As `bpm validate`: every row outside the validity envelope says so.
        let env =
            bpm_design::validate::envelope::builtin().map_err(crate::errors::Error::Internal)?;
        v.add_envelope(env);
        Ok(bpm_design::report::Format::Json.renderer().render(&v))
    })
}

/// What `_calibrate` returns: the JSON report, the fitted muscle, and each prototype's.
type Calibrated = (String, PyMuscle, Vec<(String, PyMuscle)>);

/// _calibrate(name, csv_text, fit, start, family) -> (json, muscle, [(key, muscle)])
///
/// `bpm calibrate` on a table: `fit` a list of parameter names (None: the table's default),
/// `start` the starting muscle (None: each row's prototype columns), `family` how commercial
/// rows are built (`braid` or `tube`, as `--family`).
#[pyfunction]
#[pyo3(signature = (name, text, fit = None, start = None, family = "braid".to_string()))]
fn _calibrate(
    py: Python<'_>,
    name: String,
    text: String,
    fit: Option<Vec<String>>,
    start: Option<PyMuscle>,
    family: String,
) -> PyRes<Calibrated> {
    run_detached(py, move || {
        let family =
            cal::Family::parse(&family).map_err(|e| Error::Input(format!("family: {e}")))?;
        let data = CalibrationData::parse(&name, &text)?.in_family(family);
        let fit = match fit {
            Some(list) => {
                Param::parse_list(&list.join(",")).map_err(|e| Error::Input(format!("fit: {e}")))?
            }
            None => data.default_fit(),
        };
        let c = cal::calibrate(
            &data,
            &CalibrationRequest {
                start: start.map(|m| m.inner),
                fit,
            },
        )?;
        let json = serde_json::to_string(&c)
            .map_err(|e| Error::Internal(format!("cannot serialise the calibration: {e}")))?;
        let fitted = PyMuscle {
            inner: c.muscle.clone(),
            source: format!("calibrated to {name}"),
        };
        let protos = c
            .prototypes
            .iter()
            .map(|(k, m)| {
                (
                    k.clone(),
                    PyMuscle {
                        inner: m.clone(),
                        source: format!("{k} calibrated to {name}"),
                    },
                )
            })
            .collect();
        Ok((json, fitted, protos))
    })
}

/// The valve schedule: a text like "inflate:5s,hold:2s,exhaust:3s", or inflate for
/// `duration_s`.
fn schedule(text: Option<&str>, duration_s: f64) -> Result<Vec<Phase>, Error> {
    match text {
        Some(s) => sim::parse_schedule(s).map_err(|e| Error::Input(format!("schedule: {e}"))),
        None => Ok(vec![Phase {
            kind: PhaseKind::Inflate,
            duration_s,
            opening: 1.0,
        }]),
    }
}

/// _simulate(...) -> (dict of arrays, summary JSON): `bpm simulate` of a muscle lifting a
/// hanging mass on its valves. SI arguments; pressures gauge.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (muscle, supply_pa, mass_kg, inlet_area_m2, exhaust_area_m2 = None,
    area_basis = "absolute", schedule_text = None, duration_s = 10.0, n_g = 1.3,
    deflated_length_m = None, friction_sharpness_s_per_m = None, sample_interval_s = None))]
fn _simulate<'py>(
    py: Python<'py>,
    muscle: PyMuscle,
    supply_pa: f64,
    mass_kg: f64,
    inlet_area_m2: f64,
    exhaust_area_m2: Option<f64>,
    area_basis: &str,
    schedule_text: Option<String>,
    duration_s: f64,
    n_g: f64,
    deflated_length_m: Option<f64>,
    friction_sharpness_s_per_m: Option<f64>,
    sample_interval_s: Option<f64>,
) -> PyRes<(Bound<'py, PyDict>, String)> {
    let basis = area_basis.to_string();
    let (res, summary) = run_detached(py, move || {
        let basis = match basis.as_str() {
            "absolute" => AreaBasis::Absolute,
            "gauge" => AreaBasis::Gauge,
            other => {
                return Err(Error::Input(format!(
                    "area_basis: \"{other}\" is not \"absolute\" or \"gauge\"; e.g. area_basis=\"gauge\" for the thesis's 0.00258 cm²"
                )));
            }
        };
        let phases = schedule(schedule_text.as_deref(), duration_s)?;
        let m = muscle.inner;
        let deflated = match deflated_length_m {
            Some(l) => l,
            None => sim::default_deflated_length(&m).map_err(|e| {
                Error::Input(format!(
                    "deflated_length_m (default: the frustum length at 20°): {e}"
                ))
            })?,
        };
        let mut config = sim::config(
            supply_pa,
            mass_kg,
            inlet_area_m2,
            exhaust_area_m2.unwrap_or(inlet_area_m2),
            basis,
            phases,
            n_g,
            deflated,
            friction_sharpness_s_per_m,
        );
        if let Some(dt) = sample_interval_s {
            config.sample_interval_s = dt;
        }
        let req = sim::SimRequest {
            muscle: m,
            source: muscle.source,
            config,
            given_inlet_area_m2: inlet_area_m2,
            area_basis: basis,
            tank_m3: None,
        };
        let res = bpm_design::model::dynamics::simulate(&req.muscle, &req.config)?;
        let summary = sim::summary(&req, &res)?;
        let text = serde_json::to_string(&summary)
            .map_err(|e| Error::Internal(format!("cannot serialise the summary: {e}")))?;
        Ok((res, text))
    })?;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&bpm_design::model::dynamics::Sample) -> f64| {
        res.samples.iter().map(f).collect::<Vec<f64>>()
    };
    d.set_item("t_s", col(&|s| s.t_s).into_pyarray(py))?;
    d.set_item("pressure_pa", col(&|s| s.pressure_pa).into_pyarray(py))?;
    d.set_item("length_m", col(&|s| s.length_m).into_pyarray(py))?;
    d.set_item("contraction_m", col(&|s| s.contraction_m).into_pyarray(py))?;
    d.set_item("velocity_m_s", col(&|s| s.velocity_m_s).into_pyarray(py))?;
    d.set_item("force_n", col(&|s| s.force_n).into_pyarray(py))?;
    d.set_item("inflow_kg_s", col(&|s| s.inflow_kg_s).into_pyarray(py))?;
    d.set_item("outflow_kg_s", col(&|s| s.outflow_kg_s).into_pyarray(py))?;
    let phase: Vec<i64> = res.samples.iter().map(|s| s.phase as i64).collect();
    d.set_item("phase", phase.into_pyarray(py))?;
    Ok((d, summary))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_validate, m)?)?;
    m.add_function(wrap_pyfunction!(_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(_simulate, m)?)
}
