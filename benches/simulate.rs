//! One 10-second simulation of the thesis prototype lifting 4.6 kg (Fig. 3-8), and the
//! constant-volume tank test. `cargo bench --bench simulate`.

use bpm_design::model::Muscle;
use bpm_design::model::dynamics::{Phase, PhaseKind, simulate, tank};
use bpm_design::simulate::{AreaBasis, config};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).expect("valid prototype");
    let schedule = vec![
        Phase {
            kind: PhaseKind::Inflate,
            duration_s: 6.0,
            opening: 1.0,
        },
        Phase {
            kind: PhaseKind::Exhaust,
            duration_s: 4.0,
            opening: 1.0,
        },
    ];
    let cfg = config(
        207e3,
        4.6,
        0.00258e-4,
        0.00258e-4,
        AreaBasis::Gauge,
        schedule,
        1.3,
        0.323,
        None,
    );
    let mut g = c.benchmark_group("simulate");
    g.sample_size(20);
    g.bench_function("fig_3_8_10s", |b| {
        b.iter(|| simulate(&m, &cfg).expect("runs"))
    });
    g.bench_function("tank_0.35l_10s", |b| {
        b.iter(|| tank(0.35e-3, &cfg).expect("runs"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
