//! `bpm design` and `bpm merge`: specs to output folders, shards and their merge.

use super::*;
use crate::sweep::Shard;

/// `bpm design` arguments.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// Spec files (TOML). Without any, the built-in arm-prosthesis example runs.
    #[arg(value_name = "SPEC")]
    pub specs: Vec<PathBuf>,
    /// Output folder (default ./bpm-out/<spec name>; with several specs, one folder per spec inside).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Evaluate only slice K of N of the grid (e.g. 2/8), for a job array; combine with `bpm merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// A muscle TOML to build the candidates from, instead of the spec's `design.muscle`.
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
}

/// `bpm merge` arguments.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of the shards.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result (default: the folder an unsharded run of the spec
    /// writes, ./bpm-out/<spec name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The built-in example spec (thesis chapter 1 arm prosthesis).
pub const BUILTIN_SPEC: (&str, &str) = (
    "built-in specs/arm-prosthesis.toml",
    include_str!("../../specs/arm-prosthesis.toml"),
);

fn parse_shard(s: &str) -> Result<Shard, CliError> {
    let bad = || {
        input(anyhow::anyhow!(
            "--shard: \"{s}\" is not K/N with 1 ≤ K ≤ N, e.g. --shard 2/8"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (index, count): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if index == 0 || count == 0 || index > count {
        return Err(bad());
    }
    if count > crate::sweep::MAX_SHARDS {
        return Err(input(anyhow::anyhow!(
            "--shard: \"{s}\" splits the sweep into {count} shards, more than the {} a sweep may \
             be split into; e.g. --shard 2/8",
            crate::sweep::MAX_SHARDS
        )));
    }
    Ok(Shard { index, count })
}

/// A folder name from a spec name: lower case, letters and digits (any script), dashes between
/// words. Empty when the name has no letter or digit.
pub fn slug(name: &str) -> String {
    let mut out = String::new();
    for ch in name.chars() {
        if ch.is_alphanumeric() {
            out.extend(ch.to_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_string()
}

/// The default folder name of a spec: its name's slug, else its file stem's, else `design`;
/// a shard gets `-shard-K-of-N` after it so it never lands on the unsharded result.
fn folder_name(name: &str, file: &str, shard: Shard) -> String {
    let stem = std::path::Path::new(file)
        .file_stem()
        .map_or(String::new(), |s| slug(&s.to_string_lossy()));
    let base = [slug(name), stem]
        .into_iter()
        .find(|s| !s.is_empty())
        .unwrap_or_else(|| "design".into());
    if shard == Shard::ALL {
        base
    } else {
        format!("{base}-shard-{}-of-{}", shard.index, shard.count)
    }
}

fn progress_bar(total: u64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        indicatif::ProgressDrawTarget::hidden(),
    );
    if !quiet && std::io::stderr().is_terminal() {
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent}% of {human_len} candidates, ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
    }
    bar
}

type Loaded = crate::design::LoadedSpec;

fn load(
    text: &str,
    source: crate::design::SpecSource,
    path: Option<&std::path::Path>,
    muscle: Option<&std::path::Path>,
) -> Result<Loaded, CliError> {
    crate::design::load_spec(text, source, path, muscle).map_err(input)
}

/// Refuse up front a sweep that would run longer than [`crate::sweep::MAX_RUN_SECONDS`], and
/// tell the user how long a long one will take.
fn check_bounds(
    ctx: Ctx,
    l: &Loaded,
    plan: &crate::sweep::Plan,
    shard: Shard,
) -> Result<(), CliError> {
    let est = crate::design::check_run_time(plan, shard, &l.source.file).map_err(input)?;
    let show = |s: f64| crate::units::format_si(s, crate::units::Dimension::Time);
    if est.seconds > 10.0 {
        ctx.note(&format!(
            "{}: {} candidates, about {} on {} threads",
            l.spec.name,
            est.candidates,
            show(est.seconds),
            rayon::current_num_threads()
        ));
    }
    Ok(())
}

/// Run one loaded spec into `out`; the verdict is printed to stdout.
fn design_one(
    ctx: Ctx,
    l: &Loaded,
    out: &std::path::Path,
    shard: Shard,
) -> Result<crate::design::Verdict, CliError> {
    // One plan for the estimate and the sweep.
    let plan = crate::sweep::Plan::new(&l.spec);
    check_bounds(ctx, l, &plan, shard)?;
    let spec = &l.spec;
    let inputs: Vec<crate::output::Input> = l
        .inputs
        .iter()
        .map(|p| crate::output::Input {
            path: p,
            flag: "an input of the spec",
        })
        .collect();
    // Refuse a bad --out before the sweep, not after it.
    crate::output::check_dir_not_input(out, &inputs).map_err(output_error)?;
    let total = spec.grid.candidates().div_ceil(shard.count);
    let bar = progress_bar(total, ctx.quiet);
    let t0 = std::time::Instant::now();
    let visible = std::sync::atomic::AtomicBool::new(false);
    let tick = |n: u64| {
        bar.inc(n);
        // Only runs longer than about a second get a bar.
        if !ctx.quiet
            && t0.elapsed().as_secs_f64() > 1.0
            && !visible.swap(true, std::sync::atomic::Ordering::Relaxed)
        {
            use std::io::IsTerminal;
            if std::io::stderr().is_terminal() {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        }
    };
    bar.set_message(spec.name.clone());
    let note = |s: &str| ctx.note(&format!("{}: {s}", spec.name));
    let rendered = crate::design::run_with_plan(&plan, &l.source, shard, &tick, &note);
    bar.finish_and_clear();
    let rendered = rendered.map_err(|e| match e {
        crate::design::RunError::SpeedTooLong(e) => input(e),
        crate::design::RunError::Chart(e) => CliError::Internal(e.into()),
    })?;
    let owner = crate::design::SpecSource::owner(&l.source.id, shard);
    write_result(ctx, out, &owner, &rendered.files, &inputs)?;
    write_stdout(&format!(
        "{}: {} (in {})\n",
        spec.name,
        rendered.verdict.line(),
        out.display()
    ))?;
    Ok(rendered.verdict)
}

fn source_of(path: &std::path::Path) -> crate::design::SpecSource {
    crate::design::SpecSource::of_path(path)
}

pub(super) fn design(args: DesignArgs, ctx: Ctx) -> Result<(), CliError> {
    let shard = args
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or(Shard::ALL);
    // Read and validate every spec first; a bad one is reported and the others still run.
    let mut loaded: Vec<Result<Loaded, CliError>> = Vec::new();
    if args.specs.is_empty() {
        let source = crate::design::SpecSource {
            file: BUILTIN_SPEC.0.into(),
            id: "built-in arm-prosthesis".into(),
            base: PathBuf::from("."),
        };
        loaded.push(load(BUILTIN_SPEC.1, source, None, args.muscle.as_deref()));
    }
    for path in &args.specs {
        loaded.push(
            crate::input::read_text(path, crate::input::Kind::Spec)
                .map_err(|e| {
                    input(anyhow::anyhow!(
                        "{}: cannot read the spec: {e}",
                        path.display()
                    ))
                })
                .and_then(|text| load(&text, source_of(path), Some(path), args.muscle.as_deref())),
        );
    }
    let several = loaded.len() > 1;
    let root = args.out.clone().unwrap_or_else(|| PathBuf::from("bpm-out"));
    let mut used: Vec<String> = Vec::new();
    let (mut failed, mut infeasible) = (0usize, Vec::new());
    for l in loaded {
        let result = l.and_then(|l| {
            let out = match (&args.out, several) {
                (Some(dir), false) => dir.clone(),
                _ => {
                    // Two specs of one batch never share a folder: a repeated name gets -2, -3, …
                    let name = folder_name(&l.spec.name, &l.source.file, shard);
                    let mut unique = name.clone();
                    let mut k = 2;
                    while used.contains(&unique) {
                        unique = format!("{name}-{k}");
                        k += 1;
                    }
                    used.push(unique.clone());
                    root.join(unique)
                }
            };
            design_one(ctx, &l, &out, shard).map(|v| (l.spec.name.clone(), v))
        });
        match result {
            Ok((name, crate::design::Verdict::Infeasible(_))) => infeasible.push(name),
            Ok(_) => {}
            Err(e) if several && e.exit_code() == 2 => {
                failed += 1;
                eprintln!("error: {}", e.error());
            }
            Err(e) => return Err(e),
        }
    }
    if failed > 0 {
        return Err(input(anyhow::anyhow!(
            "{failed} of {} specs failed; the others were written",
            args.specs.len().max(1)
        )));
    }
    if !infeasible.is_empty() {
        return Err(CliError::NoFeasible(anyhow::anyhow!(
            "no feasible design for {}",
            infeasible.join(", ")
        )));
    }
    Ok(())
}

pub(super) fn merge(args: MergeArgs, ctx: Ctx) -> Result<(), CliError> {
    let note = |s: &str| ctx.note(s);
    let merged = crate::design::merge(&args.dirs, &note).map_err(input)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("bpm-out").join(folder_name(&merged.spec_name, "", Shard::ALL))
    });
    let inputs: Vec<crate::output::Input> = args
        .dirs
        .iter()
        .map(|p| crate::output::Input {
            path: p,
            flag: "a shard folder to merge",
        })
        .collect();
    write_result(ctx, &out, &merged.owner, &merged.rendered.files, &inputs)?;
    write_stdout(&format!(
        "{}: {} (in {})\n",
        merged.spec_name,
        merged.rendered.verdict.line(),
        out.display()
    ))?;
    if let crate::design::Verdict::Infeasible(_) = merged.rendered.verdict {
        return Err(CliError::NoFeasible(anyhow::anyhow!(
            "no feasible design for {}",
            merged.spec_name
        )));
    }
    Ok(())
}
