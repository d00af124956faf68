//! Sweep throughput: candidate evaluations per second for the concentric thesis criterion with
//! the force-based model (three braid angles per candidate), and for the full-stroke criterion.
//!
//! `cargo bench --bench sweep` (criterion reports time per sweep; divide the grid size by it).

use bpm_design::spec;
use bpm_design::sweep::{self, Shard};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::path::Path;

fn spec_for(criterion: &str, d_o_steps: usize, pressures: usize) -> spec::DesignSpec {
    let text = format!(
        r#"name = "bench"
mode = "concentric"
[requirement]
force = "225 N"
stroke = "7 cm"
[design]
criterion = "{criterion}"
[limits]
max_pressure = "250 kPa"
[sweep]
d_o = {{ from = "0.5 cm", to = "2.5 cm", steps = {d_o_steps} }}
n = {{ from = 1, to = 10 }}
pressure = {{ from = "80 kPa", to = "280 kPa", steps = {pressures} }}
fixture_ratio = {{ from = 0.6, to = 1.4, steps = 9 }}
"#
    );
    spec::parse("bench.toml", &text, Path::new(".")).expect("valid bench spec")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    for (name, crit, d_o, p) in [
        ("thesis_1e6", "thesis", 1111, 10),
        ("thesis_1e7", "thesis", 1111, 100),
        ("full_stroke_1e6", "full-stroke", 1111, 10),
    ] {
        let s = spec_for(crit, d_o, p);
        g.throughput(Throughput::Elements(s.grid.candidates()));
        g.bench_function(name, |b| b.iter(|| sweep::run(&s, Shard::ALL, &|_| {})));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
