//! The controller hook: the same muscle, valves, gas and friction as [`simulate`](super::simulate),
//! with the valve commands chosen during the run by a sampled controller instead of a fixed
//! schedule, and the hanging mass changed at given instants (the disturbance of thesis
//! Figs. 9-4, 9-7).
//!
//! - Sampling (thesis 9.3: the LabVIEW loop ran at 0.01 s): at t_k = k T_s the controller sees
//!   the contraction, the gauge pressure and the mass ([`Observation`]) and returns a
//!   [`Command`], held constant until t_(k+1) (zero-order hold). A command opens at most one
//!   valve (thesis 9.2: "one controller active at a time; otherwise, the controllers' outputs
//!   would counteract each other"), with its opening clamped to [0, 1] (the valve's range, the
//!   limits r₁, r₂ of Fig. 9-5). Each period is run as one phase of the schedule through the
//!   same integration loop, events and valve hold as `bpm simulate`.
//! - Mass change at t_k (the first controller instant at or after the requested time): the
//!   hung mass becomes m′; a moving load picks the new mass up inelastically, v′ = m v / m′
//!   (momentum kept), and the stick/slip test of the next step decides whether it moves.
//!
//! Why a hook rather than a copy: the closed loop must be run on exactly the nonlinear model the
//! thesis's controllers were tuned for (ng1.3 of chapter 7) and that `bpm simulate` reports; a
//! second simulator would drift from it.

use super::config::{MAX_DURATION_S, Phase, PhaseKind, SimConfig, check};
use super::error::SimError;
use super::result::SimResult;
use super::rhs::{S_P, S_THETA, S_V};
use super::run::Run;
use crate::model::{ATMOSPHERE_PA, GRAVITY, Muscle, geometry};

/// Most controller periods of one run (a count): 2·10⁵ periods is 2000 s at 10 ms.
pub const MAX_PERIODS: usize = 200_000;

/// What a sampled controller sees at a sample instant. SI; pressure gauge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Time, s.
    pub t_s: f64,
    /// Contraction from the deflated length, m.
    pub contraction_m: f64,
    /// Muscle gauge pressure, Pa.
    pub pressure_pa: f64,
    /// Hanging mass, kg.
    pub mass_kg: f64,
}

/// A command held for one controller period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Which valve is open (`Hold`: both closed).
    pub kind: PhaseKind,
    /// Opening of that valve, 0…1 (values outside are clamped).
    pub opening: f64,
}

/// A sampled controller.
pub trait Controller {
    /// The command for the period that starts at `obs.t_s`.
    fn command(&mut self, obs: &Observation) -> Command;
}

/// A closed-loop run: duration, controller period and the load changes.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlPlan {
    /// Length of the run, s.
    pub duration_s: f64,
    /// Controller period T_s, s.
    pub period_s: f64,
    /// (time s, new hanging mass kg), in increasing time.
    pub mass_changes: Vec<(f64, f64)>,
}

/// A closed-loop run's result: the run itself (samples at `cfg.sample_interval_s`; their
/// `phase` is the valve open in that period: 0 none, 1 the inlet, 2 the exhaust) and the
/// commands, one per period.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlledResult {
    /// The simulation (samples, totals).
    pub sim: SimResult,
    /// The command of each period k, applied over [k T_s, (k+1) T_s).
    pub commands: Vec<Command>,
    /// The hanging mass at each sample, kg.
    pub sample_mass_kg: Vec<f64>,
}

fn code(kind: PhaseKind) -> usize {
    match kind {
        PhaseKind::Hold => 0,
        PhaseKind::Inflate => 1,
        PhaseKind::Exhaust => 2,
    }
}

/// Run muscle `m` on the valves of `cfg` (its schedule is ignored) under `ctrl` for `plan`.
pub fn simulate_controlled(
    m: &Muscle,
    cfg: &SimConfig,
    plan: &ControlPlan,
    ctrl: &mut dyn Controller,
) -> Result<ControlledResult, SimError> {
    let n = check_plan(plan)?;
    let mut cfg = cfg.clone();
    cfg.schedule = vec![Phase {
        kind: PhaseKind::Hold,
        duration_s: plan.duration_s,
        opening: 0.0,
    }];
    check(&cfg)?;
    let cfg = &cfg;
    let mut run = Run::new(m, cfg)?;
    let mut commands = Vec::with_capacity(n);
    let mut changes = plan.mass_changes.iter().peekable();
    let mut mass_at: Vec<(f64, f64)> = vec![(0.0, cfg.mass_kg)];
    for k in 0..n {
        let t_k = k as f64 * plan.period_s;
        while let Some((at, mass)) = changes.peek() {
            if *at <= t_k + 1e-9 * plan.period_s {
                run.set_mass(*mass);
                mass_at.push((t_k, *mass));
                changes.next();
            } else {
                break;
            }
        }
        let obs = run.observe(m)?;
        let cmd = limited(ctrl.command(&obs));
        let phase = Phase {
            kind: cmd.kind,
            duration_s: plan.period_s,
            opening: cmd.opening,
        };
        let t_end = ((k + 1) as f64 * plan.period_s).min(plan.duration_s);
        run.phase_until(code(cmd.kind), &phase, t_end)?;
        commands.push(cmd);
    }
    let sim = run.finish()?;
    let sample_mass_kg = sim
        .samples
        .iter()
        .map(|s| {
            let i = mass_at.partition_point(|(t, _)| *t <= s.t_s + 1e-12);
            mass_at[i.max(1) - 1].1
        })
        .collect();
    Ok(ControlledResult {
        sim,
        commands,
        sample_mass_kg,
    })
}

/// Check `plan` before any step: a positive period, a duration within [`MAX_DURATION_S`], at
/// most [`MAX_PERIODS`] controller periods (refused with the computing time they would take) and
/// positive masses. Returns the number of periods.
fn check_plan(plan: &ControlPlan) -> Result<usize, SimError> {
    let bad = |s: String| Err(SimError::Input(s));
    if !(plan.period_s.is_finite() && plan.period_s > 0.0) {
        return bad(format!(
            "controller period {} s must be greater than zero, e.g. 10 ms",
            plan.period_s
        ));
    }
    if !(plan.duration_s.is_finite() && plan.duration_s > 0.0) || plan.duration_s > MAX_DURATION_S {
        return Err(SimError::TooLong {
            duration_s: plan.duration_s,
        });
    }
    let periods = (plan.duration_s / plan.period_s - 1e-9).ceil();
    if periods > MAX_PERIODS as f64 {
        return bad(format!(
            "{periods:.0} controller periods of {} s over {} s exceed the limit of {MAX_PERIODS} \
             (about {:.0} s of computing at ~0.1 ms a period); lengthen the sample time or shorten \
             the run",
            plan.period_s,
            plan.duration_s,
            periods * 1e-4
        ));
    }
    if plan
        .mass_changes
        .iter()
        .any(|(_, m)| !(m.is_finite() && *m > 0.0))
    {
        return bad("every mass after a change must be greater than zero".into());
    }
    Ok(periods as usize)
}

/// A controller's command as the valves take it: the opening limited to [0, 1] (a non-finite
/// one closes the valve), and a closed valve a hold.
fn limited(mut cmd: Command) -> Command {
    cmd.opening = if cmd.opening.is_finite() {
        cmd.opening.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if cmd.opening == 0.0 {
        cmd.kind = PhaseKind::Hold;
    }
    cmd
}

impl Run<'_> {
    /// What a controller sees now.
    fn observe(&self, m: &Muscle) -> Result<Observation, SimError> {
        let shape = geometry::frustum_shape(m, self.y[S_THETA])?;
        Ok(Observation {
            t_s: self.t,
            contraction_m: self.l0 - shape.length_m,
            pressure_pa: self.y[S_P] - ATMOSPHERE_PA,
            mass_kg: self.model.mass_kg,
        })
    }

    /// Hang `mass_kg` instead of the present mass; a moving load keeps its momentum.
    fn set_mass(&mut self, mass_kg: f64) {
        let old = self.model.mass_kg;
        self.y[S_V] *= old / mass_kg;
        self.model.mass_kg = mass_kg;
        self.model.weight = mass_kg * GRAVITY;
        self.weight = self.model.weight;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Always(Command);
    impl Controller for Always {
        fn command(&mut self, _: &Observation) -> Command {
            self.0
        }
    }

    fn setup() -> (Muscle, SimConfig) {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        let cfg = crate::simulate::config(
            207e3,
            4.6,
            0.00258e-4,
            0.00258e-4,
            crate::simulate::AreaBasis::Gauge,
            vec![Phase {
                kind: PhaseKind::Inflate,
                duration_s: 5.0,
                opening: 1.0,
            }],
            1.3,
            0.323,
            None,
        );
        (m, cfg)
    }

    #[test]
    fn a_controller_that_always_inflates_is_the_open_loop_inflation() {
        let (m, cfg) = setup();
        let open = super::super::simulate(&m, &cfg).unwrap();
        let plan = ControlPlan {
            duration_s: 5.0,
            period_s: 0.01,
            mass_changes: vec![],
        };
        let cmd = Command {
            kind: PhaseKind::Inflate,
            opening: 1.0,
        };
        let closed = simulate_controlled(&m, &cfg, &plan, &mut Always(cmd)).unwrap();
        assert_eq!(closed.commands.len(), 500);
        assert_eq!(closed.sim.samples.len(), open.samples.len());
        // Same model, phases cut every 10 ms instead of once: equal to the integration tolerance.
        for (a, b) in open.samples.iter().zip(&closed.sim.samples) {
            assert!((a.t_s - b.t_s).abs() < 1e-9);
            assert!(
                (a.contraction_m - b.contraction_m).abs() < 2e-5,
                "{a:?} {b:?}"
            );
            assert!((a.pressure_pa - b.pressure_pa).abs() < 50.0, "{a:?} {b:?}");
        }
    }

    #[test]
    fn a_heavier_load_stretches_a_closed_muscle_and_openings_are_clamped() {
        let (m, cfg) = setup();
        let plan = ControlPlan {
            duration_s: 6.0,
            period_s: 0.01,
            mass_changes: vec![(3.0, 9.2)],
        };
        // Inflate for 2 s (an opening above 1 is clamped to 1), then hold.
        struct Then(usize);
        impl Controller for Then {
            fn command(&mut self, o: &Observation) -> Command {
                self.0 += 1;
                if o.t_s < 2.0 - 1e-9 {
                    Command {
                        kind: PhaseKind::Inflate,
                        opening: 7.0,
                    }
                } else {
                    Command {
                        kind: PhaseKind::Exhaust,
                        opening: -1.0,
                    }
                }
            }
        }
        let r = simulate_controlled(&m, &cfg, &plan, &mut Then(0)).unwrap();
        assert_eq!(r.commands[0].opening, 1.0);
        assert_eq!(r.commands[300].kind, PhaseKind::Hold);
        let at = |t: f64| {
            r.sim
                .samples
                .iter()
                .find(|s| (s.t_s - t).abs() < 1e-6)
                .unwrap()
                .contraction_m
        };
        assert!(at(2.9) > 0.01);
        assert!(at(5.9) < at(2.9) - 1e-3, "{} {}", at(2.9), at(5.9));
        assert_eq!(r.sample_mass_kg[0], 4.6);
        assert_eq!(*r.sample_mass_kg.last().unwrap(), 9.2);
    }
}
