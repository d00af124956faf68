//! `bpm control design|analyze|simulate`: arguments validated into the requests of
//! [`crate::control`].

use super::*;
use crate::control::pid::{self, Pid};
use crate::control::response;
use crate::control::simulate::{self as csim, ControlRequest, GainSource};
use crate::control::tf::{Plant, complex_text};
use crate::units::Dimension;
use serde_json::json;

/// `bpm control` arguments.
#[derive(Debug, clap::Args)]
pub struct ControlArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: ControlCommand,
}

/// `bpm control` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum ControlCommand {
    /// Design a PID (9-4) that places the dominant closed-loop poles at ζ, ω_n (root locus).
    Design(DesignArgs),
    /// Closed-loop poles, dominant ζ and ω_n, and step response of a plant with given gains.
    Analyze(AnalyzeArgs),
    /// Run the two valve PIDs on the nonlinear muscle model (setpoints, mass disturbances).
    Simulate(Box<ControlSimulateArgs>),
}

/// `bpm control design` arguments.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// The plant: "14998.601/(s^2+1.499s+0.5)" or a JSON file of `bpm identify --format json`.
    #[arg(long, allow_hyphen_values = true, value_name = "PLANT")]
    pub plant: String,
    /// Damping ratio ζ of the dominant pair, in (0, 1].
    #[arg(long, value_name = "ZETA", default_value_t = 0.9)]
    pub damping: f64,
    /// Natural frequency ω_n of the dominant pair (e.g. "0.6 rad/s"; a bare number is rad/s).
    #[arg(long, value_name = "FREQUENCY")]
    pub natural_frequency: String,
    /// Report as text or JSON.
    #[arg(long, value_enum, default_value_t = ReportFormatArg::Text)]
    pub format: ReportFormatArg,
}

/// `bpm control analyze` arguments.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// The plant, as for `design`.
    #[arg(long, allow_hyphen_values = true, value_name = "PLANT")]
    pub plant: String,
    /// The gains K_p,K_i,K_d (e.g. "7.217e-5,2.45e-5,5.015e-5").
    #[arg(long, allow_hyphen_values = true, value_name = "KP,KI,KD")]
    pub gains: String,
    /// Report as text or JSON.
    #[arg(long, value_enum, default_value_t = ReportFormatArg::Text)]
    pub format: ReportFormatArg,
}

/// `bpm control simulate` arguments.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["prototype", "muscle"])))]
#[command(group(clap::ArgGroup::new("how").required(true).args(["gains", "tune"])))]
pub struct ControlSimulateArgs {
    /// A thesis prototype code with the doumit-pet braid, e.g. n2_D1.9_E1.3_B2.0.
    #[arg(long, value_name = "CODE")]
    pub prototype: Option<String>,
    /// A muscle TOML (as `bpm design` exports for a candidate).
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
    /// Supply, load and valves (as `bpm simulate`).
    #[command(flatten)]
    pub valves: super::simulate::ValveArgs,
    /// Setpoint schedule "time:contraction,…", e.g. "0s:2cm,20s:4cm" (0 cm before the first).
    #[arg(long, value_name = "SCHEDULE")]
    pub setpoints: String,
    /// Mass changes "time:±mass,…", e.g. "60s:+4.6kg,75s:-4.6kg".
    #[arg(long, allow_hyphen_values = true, value_name = "SCHEDULE")]
    pub disturbance: Option<String>,
    /// A gains file (the gains.json a previous run wrote).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// `auto`: identify ARX models of contraction and relaxation from simulated steps and
    /// design both PIDs for --damping and --natural-frequency.
    #[arg(long, value_name = "auto")]
    pub tune: Option<String>,
    /// Damping ratio for --tune auto (Table 9-1).
    #[arg(long, value_name = "ZETA", default_value_t = 0.9)]
    pub damping: f64,
    /// Natural frequency for --tune auto: one for both, or "contraction,relaxation"
    /// (default: Table 9-1's "0.6 rad/s,0.25 rad/s").
    #[arg(long, value_name = "FREQUENCY", default_value = "0.6 rad/s,0.25 rad/s")]
    pub natural_frequency: String,
    /// Controller sample time (the thesis's LabVIEW loop: 10 ms).
    #[arg(long, value_name = "TIME", default_value = "10 ms")]
    pub sample_time: String,
    /// Length of the run.
    #[arg(long, value_name = "TIME")]
    pub duration: String,
    /// Polytropic index of the gas, 1 (isothermal) to 1.4 (adiabatic).
    #[arg(long, value_name = "N", default_value_t = 1.3)]
    pub ng: f64,
    /// Output folder (default ./bpm-out/control-<prototype or muscle file name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub(super) fn control(args: ControlArgs, ctx: Ctx) -> Result<(), CliError> {
    match args.command {
        ControlCommand::Design(a) => design(a),
        ControlCommand::Analyze(a) => analyze(a),
        ControlCommand::Simulate(a) => simulate(*a, ctx),
    }
}

/// A frequency in rad/s: "0.6 rad/s", "0.1 Hz" or a bare number (rad/s).
fn frequency(flag: &str, text: &str) -> Result<f64, CliError> {
    let t = text.trim();
    let (num, factor) = if let Some(n) = t.strip_suffix("rad/s") {
        (n, 1.0)
    } else if let Some(n) = t.strip_suffix("Hz") {
        (n, 2.0 * std::f64::consts::PI)
    } else {
        (t, 1.0)
    };
    num.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(|v| v * factor)
        .ok_or_else(|| {
            input(anyhow::anyhow!(
                "--{flag}: \"{text}\" is not a frequency; e.g. \"0.6 rad/s\" or \"0.1 Hz\""
            ))
        })
}

fn plant(text: &str) -> Result<Plant, CliError> {
    let path = std::path::Path::new(text);
    if !path.is_file() && text.trim_end().to_ascii_lowercase().ends_with(".json") {
        return Err(input(anyhow::anyhow!(
            "--plant: {text}: no such file; give a JSON file written by `bpm identify --format \
             json` or a transfer function such as \"14998.601/(s^2+1.499s+0.5)\""
        )));
    }
    let r = if path.is_file() {
        let body = read_text(path, crate::input::Kind::Json)?;
        Plant::from_identify_json(text, &body)
    } else {
        Plant::parse(text)
    };
    r.map_err(|e| input(anyhow::anyhow!("--plant: {e}")))
}

fn poles_json(p: &[crate::control::poly::Complex]) -> serde_json::Value {
    json!(
        p.iter()
            .map(|z| json!({"re": z.re, "im": z.im}))
            .collect::<Vec<_>>()
    )
}

fn poles_text(p: &[crate::control::poly::Complex]) -> String {
    p.iter()
        .map(|z| complex_text(*z))
        .collect::<Vec<_>>()
        .join(", ")
}

fn design(a: DesignArgs) -> Result<(), CliError> {
    let g = plant(&a.plant)?;
    let wn = frequency("natural-frequency", &a.natural_frequency)?;
    let d = pid::design(&g, a.damping, wn).map_err(|e| input(anyhow::anyhow!("{e}")))?;
    let step = response::step(&g, &d.pid);
    let text = match a.format {
        ReportFormatArg::Json => {
            let v = json!({
                "plant": g.to_string(),
                "kp": d.pid.kp, "ki": d.pid.ki, "kd": d.pid.kd,
                "closed_loop_poles": poles_json(&d.poles),
                "dominant": {"re": d.dominant.re, "im": d.dominant.im},
                "damping": d.zeta,
                "natural_frequency_rad_s": d.wn,
                "settling_time_s": d.settling_time_s,
                "angle_deficiency_deg": d.angle_deficiency_deg,
                "angle_error_deg": d.angle_error_deg,
                "magnitude_error": d.magnitude_error,
                "separation": d.separation,
                "separation_target": pid::SEPARATION_TARGET,
                "step": step,
            });
            serde_json::to_string_pretty(&v).map_err(|e| CliError::Internal(e.into()))? + "\n"
        }
        ReportFormatArg::Text => {
            let mut s = format!(
                "plant G(s) = {}\nrequested dominant poles: {} and its conjugate (ζ = {}, ω_n = {} rad/s)\n",
                g,
                complex_text(d.dominant),
                d.zeta,
                d.wn
            );
            s += &format!(
                "angle deficiency at s₁: {:.3}°; angle condition error {:.2e}°, magnitude condition error {:.2e}\n",
                d.angle_deficiency_deg, d.angle_error_deg, d.magnitude_error
            );
            s += &format!(
                "PID (9-4): Kp = {:.6e}, Ki = {:.6e}, Kd = {:.6e}\n",
                d.pid.kp, d.pid.ki, d.pid.kd
            );
            s += &format!("closed-loop poles: {}\n", poles_text(&d.poles));
            s += &format!(
                "other poles at least {:.3}× further left than the dominant pair (target {})\n",
                d.separation,
                pid::SEPARATION_TARGET
            );
            s += &format!("settling time 4/(ζω_n) (9-1): {:.3} s\n", d.settling_time_s);
            if let Some(st) = &step {
                s += &step_text(st);
            }
            s
        }
    };
    write_stdout(&text)
}

fn step_text(st: &response::StepFigures) -> String {
    format!(
        "linear loop step response: rise 10–90 % {}, overshoot {:.2} %, 2 % settling {}\n",
        st.rise_time_s.map_or("-".into(), |v| format!("{v:.3} s")),
        st.overshoot_pct,
        st.settling_time_s
            .map_or("-".into(), |v| format!("{v:.3} s"))
    )
}

fn analyze(a: AnalyzeArgs) -> Result<(), CliError> {
    let g = plant(&a.plant)?;
    let parts: Vec<f64> = a
        .gains
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()
        .filter(|v: &Vec<f64>| v.len() == 3 && v.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            input(anyhow::anyhow!(
                "--gains: \"{}\" is not three numbers KP,KI,KD; e.g. --gains 7.217e-5,2.45e-5,5.015e-5",
                a.gains
            ))
        })?;
    let c = Pid {
        kp: parts[0],
        ki: parts[1],
        kd: parts[2],
    };
    let lp = response::closed_loop(&g, &c);
    let step = response::step(&g, &c);
    let text = match a.format {
        ReportFormatArg::Json => {
            let v = json!({
                "plant": g.to_string(),
                "kp": c.kp, "ki": c.ki, "kd": c.kd,
                "closed_loop_poles": poles_json(&lp.poles),
                "stable": lp.stable,
                "dominant": {"re": lp.dominant.re, "im": lp.dominant.im},
                "damping": lp.zeta,
                "natural_frequency_rad_s": lp.wn,
                "separation": lp.separation,
                "step": step,
            });
            serde_json::to_string_pretty(&v).map_err(|e| CliError::Internal(e.into()))? + "\n"
        }
        ReportFormatArg::Text => {
            let mut s = format!(
                "plant G(s) = {g}\nPID (9-4): Kp = {:e}, Ki = {:e}, Kd = {:e}\nclosed-loop poles: {}\n",
                c.kp,
                c.ki,
                c.kd,
                poles_text(&lp.poles)
            );
            if lp.stable {
                s += &format!(
                    "dominant pole {}: ζ = {:.4}, ω_n = {:.4} rad/s; other poles {:.3}× further left\n",
                    complex_text(lp.dominant),
                    lp.zeta,
                    lp.wn,
                    lp.separation
                );
            } else {
                s += "the closed loop is UNSTABLE (a pole with Re s ≥ 0)\n";
            }
            if let Some(st) = &step {
                s += &step_text(st);
            }
            s
        }
    };
    write_stdout(&text)
}

fn simulate(a: ControlSimulateArgs, ctx: Ctx) -> Result<(), CliError> {
    use crate::simulate as sim;
    let v = a.valves.resolve()?;
    let (period, duration) = timing(&a)?;
    let setpoints = csim::parse_setpoints(&a.setpoints)
        .map_err(|e| input(anyhow::anyhow!("--setpoints: {e}")))?;
    let disturbances = match &a.disturbance {
        Some(d) => {
            csim::parse_disturbances(d).map_err(|e| input(anyhow::anyhow!("--disturbance: {e}")))?
        }
        None => Vec::new(),
    };
    let (muscle, source) =
        super::simulate::named_muscle(a.prototype.as_deref(), a.muscle.as_deref())?
            .expect("clap requires --prototype or --muscle");
    let deflated = sim::default_deflated_length(&muscle).map_err(input)?;
    let placeholder = vec![crate::model::dynamics::Phase {
        kind: crate::model::dynamics::PhaseKind::Hold,
        duration_s: duration,
        opening: 0.0,
    }];
    let config = sim::config(
        v.supply_pa,
        v.mass_kg,
        v.inlet_m2,
        v.exhaust_m2,
        v.basis,
        placeholder,
        a.ng,
        deflated,
        None,
    );
    let req = ControlRequest {
        muscle,
        source,
        config,
        setpoints,
        disturbances,
        gains: gain_source(&a)?,
        period_s: period,
        duration_s: duration,
    };
    csim::check(&req).map_err(|e| input(anyhow::anyhow!("{e}")))?;
    let outcome = csim::run_loop(&req).map_err(|e| input(anyhow::anyhow!("{e}")))?;
    let files = csim::files(&req, &outcome).map_err(|e| CliError::Internal(anyhow::anyhow!(e)))?;
    let owner = super::simulate::sim_owner("control simulate", a.muscle.as_deref(), &req.source);
    let out = a.out.clone().unwrap_or_else(|| {
        super::simulate::default_out("control", a.muscle.as_deref(), &req.source)
    });
    write_result(ctx, &out, &owner, &files, &file_inputs(&a))?;
    for s in csim::steps(&req, &outcome.result) {
        ctx.note(&format!(
            "step at {} s to {} cm: overshoot {} %, settled {}, steady error {} cm",
            s.at_s,
            s.target_cm,
            s.overshoot_pct,
            s.settling_time_s
                .map_or("never".into(), |v| format!("after {v} s")),
            s.steady_error_cm
        ));
    }
    Ok(())
}

/// `--sample-time` and `--duration` in s, refused up front when the run would be unbounded.
fn timing(a: &ControlSimulateArgs) -> Result<(f64, f64), CliError> {
    let period = quantity("sample-time", &a.sample_time, Dimension::Time)?;
    let duration = quantity("duration", &a.duration, Dimension::Time)?;
    if !(period > 0.0 && period <= 1.0) {
        return Err(input(anyhow::anyhow!(
            "--sample-time: {} must be within (0, 1 s]; the thesis's controller ran at 10 ms",
            a.sample_time
        )));
    }
    if period < 1e-4 {
        return Err(input(anyhow::anyhow!(
            "--sample-time: {} is below 0.1 ms; every period is a phase of the integrator, so \
             this would take {:.0} s of computing per simulated second; use 1 ms or more",
            a.sample_time,
            1e-4 / period * 10.0
        )));
    }
    let periods = duration / period;
    // A run holds at least one controller period: the controller's first command is what the run
    // reports on (a run shorter than that has no command to show).
    if duration.is_nan() || duration < period {
        return Err(input(anyhow::anyhow!(
            "--duration {}: a run lasts at least one controller period (--sample-time {} = {} s) \
             and at most {} periods ({} s); e.g. --duration 60s",
            a.duration,
            a.sample_time,
            period,
            dynamics_max_periods(),
            dynamics_max_periods() as f64 * period
        )));
    }
    if periods > dynamics_max_periods() as f64 {
        return Err(input(anyhow::anyhow!(
            "--duration {} at --sample-time {}: {periods:.0} controller periods, over the limit \
             of {} (an estimated {:.0} s of computing at ~0.1 ms a period); the valid range is one \
             period ({} s) to {} s; shorten the run or lengthen the sample time",
            a.duration,
            a.sample_time,
            dynamics_max_periods(),
            periods * 1e-4,
            period,
            dynamics_max_periods() as f64 * period
        )));
    }
    Ok((period, duration))
}

/// The gains: a `--gains` file, or `--tune auto` with its damping and natural frequencies.
fn gain_source(a: &ControlSimulateArgs) -> Result<GainSource, CliError> {
    match (&a.gains, &a.tune) {
        (Some(path), _) => {
            let body = read_text(path, crate::input::Kind::Json)?;
            Ok(GainSource::Given(
                csim::parse_gains(&path.display().to_string(), &body)
                    .map_err(|e| input(anyhow::anyhow!("--gains: {e}")))?,
            ))
        }
        (None, Some(t)) if t == "auto" => {
            let parts: Vec<&str> = a.natural_frequency.split(',').collect();
            let (c, r) = match parts.as_slice() {
                [one] => {
                    let w = frequency("natural-frequency", one)?;
                    (w, w)
                }
                [c, r] => (
                    frequency("natural-frequency", c)?,
                    frequency("natural-frequency", r)?,
                ),
                _ => {
                    return Err(input(anyhow::anyhow!(
                        "--natural-frequency: give one or two frequencies, e.g. \"0.6 rad/s,0.25 rad/s\""
                    )));
                }
            };
            if !(a.damping > 0.0 && a.damping <= 1.0) {
                return Err(input(anyhow::anyhow!(
                    "--damping: {} is outside (0, 1], e.g. --damping 0.9",
                    a.damping
                )));
            }
            Ok(GainSource::Auto {
                zeta: a.damping,
                wn_contraction: c,
                wn_relaxation: r,
            })
        }
        (None, Some(t)) => Err(input(anyhow::anyhow!(
            "--tune: \"{t}\" is not a tuning method; the one there is: --tune auto"
        ))),
        (None, None) => unreachable!("clap requires --gains or --tune"),
    }
}

/// The files the run reads, which its result must not overwrite.
fn file_inputs(a: &ControlSimulateArgs) -> Vec<crate::output::Input<'_>> {
    let mut inputs = Vec::new();
    if let Some(m) = &a.muscle {
        inputs.push(crate::output::Input {
            path: m,
            flag: "--muscle",
        });
    }
    if let Some(g) = &a.gains {
        inputs.push(crate::output::Input {
            path: g,
            flag: "--gains",
        });
    }
    inputs
}

fn dynamics_max_periods() -> usize {
    crate::model::dynamics::MAX_PERIODS
}
